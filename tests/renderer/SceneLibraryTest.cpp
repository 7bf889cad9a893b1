// The scene library behind `bodhi serve --scenes`: parses on its worker, lists metadata from any
// thread, reports refusals by the loader's message, and re-parses what its budget evicted.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <future>
#include <string>
#include <vector>

#include "renderer/scene/SceneLibrary.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;

TEST(SceneLibrary, ListsTrianglesAndBoundsAndRefusalsOfAFolder) {
    auto dir = test::tempDir("library");
    test::writeScene(dir, "quad", {test::quad(1, 0.0f, {-1, -2}, {3, 4})});
    test::writeScene(dir, "sphere", {test::uvSphere({0, 0, 0}, 1.0f, 8, 4)});
    std::ofstream(dir / "broken.gltf") << "{ not json";
    std::ofstream(dir / "notes.txt") << "not a scene";
    std::vector<std::string> skipped;
    auto files = scene::scenesInFolder(dir.string(), &skipped);
    ASSERT_EQ(files.size(), 3u);
    EXPECT_TRUE(skipped.empty());

    scene::SceneLibrary lib({}, 1ull << 30);
    for (const auto& [name, path] : files) lib.add(name, path);
    EXPECT_EQ(lib.get("quad")->triangleCount(), 2u);
    EXPECT_GT(lib.get("sphere")->triangleCount(), 8u);
    try {
        lib.get("broken");
        FAIL() << "a broken file must not load";
    } catch (const scene::SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("not a loadable glTF"), std::string::npos) << e.what();
    }
    EXPECT_THROW(lib.get("nothing"), scene::SceneError);
    std::map<std::string, protocol::SceneEntry> byName;
    for (const auto& e : lib.list()) byName[e.name] = e;
    EXPECT_EQ(byName["quad"].state, "ready");
    EXPECT_EQ(byName["quad"].triangles, 2u);
    EXPECT_EQ(byName["quad"].boundsMin, (std::array<float, 3>{-1, 0, -2}));
    EXPECT_EQ(byName["quad"].boundsMax, (std::array<float, 3>{3, 0, 4}));
    EXPECT_EQ(byName["broken"].state, "refused");
    EXPECT_NE(byName["broken"].error.find("broken.gltf"), std::string::npos);
}

TEST(SceneLibrary, AGlbWinsANameClashWithAGltf) {
    auto dir = test::tempDir("library");
    auto gltf = test::writeScene(dir, "model", {test::quad(1, 0.0f, {0, 0}, {1, 1})});
    std::filesystem::copy_file(gltf, dir / "model.glb");
    std::vector<std::string> skipped;
    auto files = scene::scenesInFolder(dir.string(), &skipped);
    ASSERT_EQ(files.size(), 1u);
    EXPECT_EQ(std::filesystem::path(files["model"]).extension(), ".glb");
    ASSERT_EQ(skipped.size(), 1u);
}

TEST(SceneLibrary, WhatTheBudgetEvictsIsParsedAgainOnDemand) {
    auto dir = test::tempDir("library");
    auto a = test::writeScene(dir, "a", {test::quad(1, 0.0f, {0, 0}, {1, 1})});
    auto b = test::writeScene(dir, "b", {test::uvSphere({0, 0, 0}, 1.0f, 8, 4)});
    scene::SceneLibrary lib({}, 1);  // room for the newest parse only
    lib.add("a", a);
    lib.add("b", b);
    auto first = lib.get("a");
    auto second = lib.get("b");
    auto again = lib.get("a");  // evicted by b: parsed again, same content
    EXPECT_EQ(again->triangleCount(), first->triangleCount());
    EXPECT_EQ(second->triangleCount(), lib.get("b")->triangleCount());
}

// A get() woken by one parse used to find its scene evicted by the next parse (the prefetch
// racing ahead) and wait for ever: its scene is now kept while it waits, and asked for again
// if it was evicted before. Many fresh libraries with a budget for one scene make the race
// likely; the whole loop must finish (it hung within ~15 rounds before the fix).
TEST(SceneLibrary, AWaitingGetIsNeverLeftWaitingWhenTheNextParseEvictsItsScene) {
    auto dir = test::tempDir("library-race");
    const std::vector<std::string> files = {
        test::writeScene(dir, "a", {test::quad(1, 0.0f, {0, 0}, {1, 1})}),
        test::writeScene(dir, "b", {test::uvSphere({0, 0, 0}, 1.0f, 8, 4)}),
        test::writeScene(dir, "c", {test::quad(2, 0.0f, {0, 0}, {1, 1})})};
    auto rounds = std::async(std::launch::async, [&] {
        for (int round = 0; round < 200; ++round) {
            scene::SceneLibrary lib({}, 1);  // room for the newest parse only
            for (std::size_t i = 0; i < files.size(); ++i)
                lib.add(std::string(1, char('a' + i)), files[i]);
            for (const char* name : {"a", "b", "c", "a"}) EXPECT_TRUE(lib.get(name)) << name;
        }
    });
    if (rounds.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
        std::fprintf(stderr, "a get() was left waiting: the library hangs\n");
        std::abort();  // the future would block on destruction: end the test run here
    }
    rounds.get();
}
