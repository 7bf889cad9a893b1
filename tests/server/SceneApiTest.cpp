// Scene limits and the scene list through the server: flags set the limits the renderer gets,
// /api/v1/info reports them, /api/v1/scenes lists what the renderer's library knows.
#include <gtest/gtest.h>

#include <httplib.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "app/ServeCommand.h"
#include "server/ServerConfig.h"
#include "tests/server/TestServer.h"

using namespace bodhi;
using nlohmann::json;

namespace {

// Reports the limits it was created with and a fixed scene list.
class ListingRenderer final : public core::FrameRenderer {
public:
    explicit ListingRenderer(core::SceneLimits l) : mLimits(l) {}
    core::FrameImage render(const core::FrameDesc&) override {
        core::FrameImage f;
        f.error = "not drawing";
        return f;
    }
    core::RendererInfo info() const override {
        core::RendererInfo i;
        i.scenes = {"default", "engine", "broken"};
        i.skies = {"default"};
        i.sceneLimits = mLimits;
        i.sceneList = [] {
            core::SceneEntry ready{"engine", "ready", 42, {-1, 0, -2}, {1, 3, 2}, 1000, ""};
            core::SceneEntry refused{"broken", "refused", 0, {}, {}, 0, "broken.gltf: no"};
            return std::vector<core::SceneEntry>{ready, refused};
        };
        return i;
    }

private:
    core::SceneLimits mLimits;
};

}  // namespace

TEST(SceneLimitFlags, SetTheLimitsAndAppearInTheHelpWithTheirDefaults) {
    server::ServerConfig c;
    std::string err;
    bool help = false;
    const char* argv[] = {"serve", "--max-triangles", "5", "--max-image-pixels=77", "--scenes", "/tmp"};
    ASSERT_TRUE(app::parseServeArgs(6, const_cast<char**>(argv), c, err, help)) << err;
    EXPECT_EQ(c.sceneLimits.triangles, 5u);
    EXPECT_EQ(c.sceneLimits.imagePixels, 77u);
    EXPECT_EQ(c.sceneLimits.nodeInstances, core::SceneLimits{}.nodeInstances);
    EXPECT_EQ(c.scenesDir, "/tmp");
    const char* bad[] = {"serve", "--max-triangles", "-3"};
    server::ServerConfig c2;
    EXPECT_FALSE(app::parseServeArgs(3, const_cast<char**>(bad), c2, err, help));
    std::ostringstream usage;
    usage << app::serveHelp();
    for (const auto& f : core::kSceneLimitFields)
        EXPECT_NE(usage.str().find(std::string(f.flag)), std::string::npos) << f.flag;
    EXPECT_NE(usage.str().find("BODHI_MAX_NODE_INSTANCES"), std::string::npos);
    const std::string shown =
        "--max-node-instances V=" + std::to_string(core::SceneLimits{}.nodeInstances);
    EXPECT_NE(usage.str().find(shown), std::string::npos) << "the default, from SceneLimits";
    // Every serve flag with a value shows its default from ServerConfig{}, not from its help.
    EXPECT_NE(usage.str().find("--port V=" + std::to_string(server::ServerConfig{}.port)),
              std::string::npos);
    EXPECT_EQ(usage.str().find("(8080)"), std::string::npos);
}

TEST(SceneApi, InfoReportsTheSceneLimitsAndScenesListsTheLibrary) {
    auto cfg = test::testConfig();
    cfg.sceneLimits.triangles = 123;
    server::Server s(cfg, [](const server::ServerConfig& c) {
        return std::make_unique<ListingRenderer>(c.sceneLimits);
    });
    s.start();
    httplib::Client cli("127.0.0.1", s.port());
    const json info = json::parse(cli.Get("/api/v1/info")->body);
    EXPECT_EQ(info["scene_limits"]["max_triangles"], 123);
    EXPECT_EQ(info["scene_limits"]["max_node_instances"], core::SceneLimits{}.nodeInstances);
    EXPECT_EQ(info["scene_limits"].size(), core::kSceneLimitFields.size());
    const json scenes = json::parse(cli.Get("/api/v1/scenes")->body);
    EXPECT_EQ(scenes["scenes"], json({"default", "engine", "broken"}));
    ASSERT_EQ(scenes["details"].size(), 2u);
    EXPECT_EQ(scenes["details"][0]["name"], "engine");
    EXPECT_EQ(scenes["details"][0]["triangles"], 42);
    EXPECT_EQ(scenes["details"][0]["bounds"]["max"], json({1, 3, 2}));
    EXPECT_EQ(scenes["details"][1]["state"], "refused");
    EXPECT_EQ(scenes["details"][1]["error"], "broken.gltf: no");
    EXPECT_FALSE(scenes["details"][1].contains("triangles"));
}

TEST(SceneApi, APatchNamingARefusedSceneIsRefusedAndAnUnknownOneIs404) {
    server::Server s(test::testConfig(), [](const server::ServerConfig& c) {
        return std::make_unique<ListingRenderer>(c.sceneLimits);
    });
    s.start();
    httplib::Client cli("127.0.0.1", s.port());
    auto created = cli.Post("/api/v1/sessions", "{}", "application/json");
    ASSERT_TRUE(created);
    ASSERT_EQ(created->status, 201) << created->body;
    const std::string id = json::parse(created->body)["id"];
    auto refused =
        cli.Patch("/api/v1/sessions/" + id, R"({"desc": {"scene": "broken"}})", "application/json");
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->status, 422) << refused->body;
    const json err = json::parse(refused->body)["error"];
    EXPECT_EQ(err["code"], "scene_refused");
    EXPECT_EQ(err["field"], "scene");
    EXPECT_NE(err["message"].get<std::string>().find("broken.gltf: no"), std::string::npos);
    auto ghost =
        cli.Patch("/api/v1/sessions/" + id, R"({"desc": {"scene": "ghost"}})", "application/json");
    ASSERT_TRUE(ghost);
    EXPECT_EQ(ghost->status, 404);
    auto ok =
        cli.Patch("/api/v1/sessions/" + id, R"({"desc": {"scene": "engine"}})", "application/json");
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->status, 200) << ok->body;
    auto render = cli.Post("/api/v1/render", R"({"width": 16, "height": 16, "scene": "broken"})",
                           "application/json");
    ASSERT_TRUE(render);
    EXPECT_EQ(render->status, 422);
}

TEST(SceneLimitFlags, ASceneCacheBelowTheMinimumSaysWhatTheMinimumIs) {
    server::ServerConfig c;
    std::string err;
    bool help = false;
    const char* argv[] = {"serve", "--scene-cache-bytes", "1000000"};
    EXPECT_FALSE(app::parseServeArgs(3, const_cast<char**>(argv), c, err, help));
    EXPECT_NE(err.find("1048576"), std::string::npos) << err;
    const char* range[] = {"serve", "--max-sessions", "0"};
    EXPECT_FALSE(app::parseServeArgs(3, const_cast<char**>(range), c, err, help));
    EXPECT_NE(err.find("from 1 to"), std::string::npos) << err;
}
