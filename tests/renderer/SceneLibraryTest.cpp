// The scene library behind `bodhi serve --scenes`: parses on its worker, lists metadata from any
// thread, reports refusals by the loader's message, and re-parses what its budget evicted.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <future>
#include <string>
#include <thread>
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
    std::map<std::string, core::SceneEntry> byName;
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

// A get() woken by one parse must not find its scene evicted by the next parse (the prefetch
// racing ahead) and wait for ever: its scene is kept while it waits, and asked for again if it
// was evicted before. Many fresh libraries with a budget for one scene make the race likely; the
// whole loop must finish.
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

namespace {
/// Polls list() until `ok` holds for the entry named `name` (nullptr: not listed), up to 10 s.
template <class F>
bool eventually(const scene::SceneLibrary& lib, const std::string& name, F ok) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < end) {
        const core::SceneEntry* found = nullptr;
        const auto entries = lib.list();
        for (const auto& e : entries)
            if (e.name == name) found = &e;
        if (ok(found)) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
}
}  // namespace

TEST(SceneLibrary, FollowsItsFolderAddedFixedReplacedAndRemovedFiles) {
    auto dir = test::tempDir("library-watch");
    auto outside = test::tempDir("library-outside");
    const auto big = test::writeScene(dir, "big", {test::uvSphere({0, 0, 0}, 1.0f, 64, 32)});
    const auto a = test::writeScene(dir, "a", {test::quad(1, 0.0f, {0, 0}, {1, 1})});
    test::writeScene(dir, "my model", {test::quad(1, 0.0f, {0, 0}, {1, 1})});
    const auto away = test::writeScene(outside, "away", {test::quad(1, 0.0f, {0, 0}, {1, 1})});
    std::filesystem::create_symlink(away, dir / "link.gltf");
    const auto drawn = scene::loadGltf(big).triangleCount();
    scene::SceneLibrary lib({}, 1ull << 30);
    std::vector<std::string> skipped;
    lib.watch(dir.string(), &skipped);
    std::string why;
    for (const auto& s : skipped) why += s + "\n";
    EXPECT_NE(why.find("my model.gltf"), std::string::npos) << why;
    EXPECT_NE(why.find("link.gltf: a symbolic link that leads outside"), std::string::npos) << why;
    EXPECT_EQ(why.find(dir.string()), std::string::npos) << "no server paths: " << why;
    // Listed triangles are the drawn ones, not the levels of detail built beside them.
    EXPECT_GT(lib.get("big")->triangleCount(), drawn) << "the sphere should have LODs";
    ASSERT_TRUE(eventually(lib, "big", [&](auto* e) { return e && e->state == "ready"; }));
    EXPECT_TRUE(eventually(lib, "big", [&](auto* e) { return e && e->triangles == drawn; }));
    EXPECT_TRUE(eventually(lib, "link", [](auto* e) { return !e; }));

    // A new broken file appears refused, without the folder in its message; fixed, it loads.
    std::ofstream(dir / "late.gltf") << "{ not json";
    ASSERT_TRUE(eventually(lib, "late", [](auto* e) { return e && e->state == "refused"; }));
    for (const auto& e : lib.list())
        if (e.name == "late") {
            EXPECT_NE(e.error.find("late.gltf"), std::string::npos) << e.error;
            EXPECT_EQ(e.error.find(dir.string()), std::string::npos) << e.error;
        }
    test::writeScene(dir, "late", {test::quad(1, 0.0f, {0, 0}, {1, 1})});
    EXPECT_TRUE(eventually(lib, "late", [](auto* e) { return e && e->state == "ready"; }));

    // A replaced file is served with its new content.
    const auto before = lib.generation("a");
    EXPECT_EQ(lib.get("a")->triangleCount(), 2u);
    test::writeScene(dir, "a", {test::uvSphere({0, 0, 0}, 1.0f, 8, 4)});
    EXPECT_TRUE(
        eventually(lib, "a", [](auto* e) { return e && e->state == "ready" && e->triangles > 2; }));
    EXPECT_NE(lib.generation("a"), before);
    EXPECT_GT(lib.get("a")->triangleCount(), 2u);

    // A removed one goes.
    std::filesystem::remove(a);
    EXPECT_TRUE(eventually(lib, "a", [](auto* e) { return !e; }));
    EXPECT_EQ(lib.generation("a"), 0u);
}
