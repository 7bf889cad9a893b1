#include <gtest/gtest.h>

#include <httplib.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "app/ServeCommand.h"
#include "codec/ImageCodec.h"
#include "core/AutoQualityTable.h"
#include "core/Paths.h"
#include "protocol/Json.h"
#include "server/ServerConfig.h"
#include "tests/server/TestServer.h"

using namespace bodhi;
using nlohmann::json;

namespace {

class Rest : public ::testing::Test {
protected:
    void SetUp() override {
        srv = std::make_unique<test::TestServer>();
        cli = std::make_unique<httplib::Client>("127.0.0.1", srv->port());
        cli->set_read_timeout(10, 0);
    }
    httplib::Result render(const std::string& body, httplib::Headers h = {}) {
        return cli->Post("/api/v1/render", h, body, "application/json");
    }
    // Asserts the one error shape and returns the error object.
    static json errorOf(const httplib::Result& r, int status) {
        EXPECT_TRUE(r);
        if (!r) return {};
        EXPECT_EQ(r->status, status) << r->body;
        EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
        json j = json::parse(r->body, nullptr, false);
        EXPECT_TRUE(j.is_object() && j.contains("error")) << r->body;
        if (!j.is_object() || !j.contains("error")) return {};
        const json& e = j["error"];
        EXPECT_TRUE(e["code"].is_string());
        EXPECT_TRUE(e["message"].is_string());
        EXPECT_TRUE(e["field"].is_string());
        return e;
    }
    static std::span<const std::uint8_t> bytes(const std::string& s) {
        return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
    }

    std::unique_ptr<test::TestServer> srv;
    std::unique_ptr<httplib::Client> cli;
};

/// `bodhi serve` with `flags`, parsed into `c`.
bool parseServe(std::vector<const char*> flags, server::ServerConfig& c, std::string& error) {
    flags.insert(flags.begin(), "serve");
    bool help = false;
    return app::parseServeArgs(static_cast<int>(flags.size()), const_cast<char**>(flags.data()),
                               c, error, help);
}

}  // namespace

TEST_F(Rest, RenderReturnsADecodableJpegOfTheAskedSize) {
    auto r = render(R"({"width": 96, "height": 48})");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "image/jpeg");
    const auto img = codec::decodeJpeg(bytes(r->body));
    EXPECT_EQ(img.width, 96);
    EXPECT_EQ(img.height, 48);
}

TEST_F(Rest, RenderWithAnEmptyBodyUsesTheDefaults) {
    auto r = cli->Post("/api/v1/render", "", "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    const auto img = codec::decodeJpeg(bytes(r->body));
    EXPECT_EQ(img.width, 1280);
    EXPECT_EQ(img.height, 720);
}

TEST_F(Rest, RenderReturnsPngAndExr) {
    auto png = render(R"({"width": 40, "height": 30, "format": "png"})");
    ASSERT_TRUE(png);
    ASSERT_EQ(png->status, 200);
    EXPECT_EQ(png->get_header_value("Content-Type"), "image/png");
    EXPECT_EQ(codec::decodePng(bytes(png->body)).width, 40);

    auto exr = render(R"({"width": 40, "height": 30, "format": "exr"})");
    ASSERT_TRUE(exr);
    ASSERT_EQ(exr->status, 200);
    EXPECT_EQ(exr->get_header_value("Content-Type"), "image/x-exr");
    const auto img = codec::decodeExr(bytes(exr->body));
    EXPECT_EQ(img.height, 30);
    ASSERT_FALSE(img.rgba32f.empty());
    float maxV = 0;
    for (float v : img.rgba32f) maxV = std::max(maxV, v);
    EXPECT_GT(maxV, 1.0f) << "EXR keeps values above 1";
}

TEST_F(Rest, EveryStageRendersByName) {
    std::set<std::string> distinct;
    for (auto name : core::kStageNames) {
        const std::string body = R"({"width": 32, "height": 16, "format": "png", "stage": ")" +
                                 std::string(name) + "\"}";
        auto r = render(body);
        ASSERT_TRUE(r);
        ASSERT_EQ(r->status, 200) << name << ": " << r->body;
        EXPECT_EQ(r->get_header_value("X-Bodhi-Stage"), name);
        const auto img = codec::decodePng(bytes(r->body));
        EXPECT_EQ(img.width, 32);
        distinct.insert(std::string(img.rgba8.begin(), img.rgba8.end()));
    }
    EXPECT_EQ(distinct.size(), core::kStageCount) << "each stage is its own image";
}

TEST_F(Rest, ImageHeadersCarryPerPassGpuTimes) {
    auto r = render(R"({"width": 32, "height": 32, "stage": "depth"})");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->get_header_value("X-Bodhi-Gpu-Ms"), "depth=0.100");
    EXPECT_EQ(r->get_header_value("X-Bodhi-Gpu-Total-Ms"), "0.100");
    EXPECT_FALSE(r->get_header_value("X-Bodhi-Encode-Ms").empty());
    EXPECT_FALSE(r->get_header_value("X-Bodhi-Readback-Ms").empty());
}

TEST_F(Rest, EtagComesFromTheDescAndIfNoneMatchGives304) {
    const std::string body = R"({"width": 64, "height": 64, "camera": {"eye": [3, 1, 2]}})";
    auto first = render(body);
    ASSERT_TRUE(first);
    const std::string etag = first->get_header_value("ETag");
    EXPECT_EQ(etag, "\"" + protocol::frameDescHashHex(protocol::parseFrameDesc(body)) + "\"");
    EXPECT_EQ(first->get_header_value("X-Bodhi-Cache"), "miss");

    // Same desc written differently: same hash, served from the cache without a render.
    const int rendersBefore = srv->probe->renders;
    auto again = render(R"({"camera": {"eye": [3, 1, 2]}, "height": 64, "width": 64})");
    ASSERT_TRUE(again);
    EXPECT_EQ(again->get_header_value("ETag"), etag);
    EXPECT_EQ(again->get_header_value("X-Bodhi-Cache"), "hit");
    EXPECT_EQ(again->body, first->body);
    EXPECT_EQ(srv->probe->renders, rendersBefore);

    auto nm = render(body, {{"If-None-Match", etag}});
    ASSERT_TRUE(nm);
    EXPECT_EQ(nm->status, 304);
    EXPECT_TRUE(nm->body.empty());
    EXPECT_EQ(nm->get_header_value("ETag"), etag);

    auto other = render(R"({"width": 64, "height": 64, "camera": {"eye": [3, 1, 2.5]}})",
                        {{"If-None-Match", etag}});
    ASSERT_TRUE(other);
    EXPECT_EQ(other->status, 200);
    EXPECT_NE(other->get_header_value("ETag"), etag);
    const auto a = codec::decodeJpeg(bytes(first->body));
    const auto b = codec::decodeJpeg(bytes(other->body));
    EXPECT_NE(a.rgba8, b.rgba8) << "a camera change changes the pixels";
}

TEST_F(Rest, BadInputGets400NamingTheField) {
    auto e = errorOf(render(R"({"camera": {"fov_deg": 400}})"), 400);
    EXPECT_EQ(e["field"], "camera.fov_deg");
    EXPECT_EQ(e["code"], "invalid_field");
    EXPECT_EQ(errorOf(render(R"({"width": "big"})"), 400)["field"], "width");
    EXPECT_EQ(errorOf(render(R"({"zoom": 2})"), 400)["field"], "zoom");
    EXPECT_EQ(errorOf(render(R"({"light": {"intensity": -1}})"), 400)["field"], "light.intensity");
    EXPECT_EQ(errorOf(render(R"({"width": 64)"), 400)["code"], "bad_request");
    EXPECT_EQ(errorOf(render("\xff\xfe garbage"), 400)["field"], "");
    EXPECT_EQ(errorOf(render(R"({"stages": ["depth", "final"]})"), 400)["field"], "stages");
}

TEST_F(Rest, UnknownStageSceneOrSkyIs404) {
    auto e = errorOf(render(R"({"stage": "bloom"})"), 404);
    EXPECT_EQ(e["code"], "unknown_stage");
    EXPECT_EQ(e["field"], "stage");
    EXPECT_EQ(errorOf(render(R"({"scene": "atlantis"})"), 404)["code"], "unknown_scene");
    EXPECT_EQ(errorOf(render(R"({"sky": "mars"})"), 404)["code"], "unknown_sky");
    auto ok = render(R"({"scene": "sponza", "sky": "sunset", "width": 16, "height": 16})");
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->status, 200);
}

TEST_F(Rest, OverTheLimitsIs413) {
    // Valid per protocol (<= 8192) but over this server's --max-size of 2048.
    EXPECT_EQ(errorOf(render(R"({"width": 4096, "height": 64})"), 413)["field"], "width");
    EXPECT_EQ(errorOf(render(R"({"width": 64, "height": 3000})"), 413)["field"], "height");
    // Supersampling renders at that multiple of the size: 1200 x 2 is over 2048.
    EXPECT_EQ(errorOf(render(R"({"width": 1200, "height": 64, "quality": {"supersample": 2}})"),
                      413)["field"],
              "quality.supersample");
    std::string big = R"({"scene": "default", "pad": ")" + std::string(70 * 1024, 'x') + "\"}";
    auto e = errorOf(render(big), 413);
    EXPECT_EQ(e["code"], "too_large");
}

TEST_F(Rest, UnknownEndpointsAndMethods) {
    EXPECT_EQ(errorOf(cli->Get("/api/v1/nothing"), 404)["code"], "not_found");
    EXPECT_EQ(errorOf(cli->Get("/api/v2/info"), 404)["code"], "not_found");
    EXPECT_EQ(errorOf(cli->Get("/api/v1/render"), 405)["code"], "method_not_allowed");
    EXPECT_EQ(errorOf(cli->Post("/api/v1/info", "", "text/plain"), 405)["code"],
              "method_not_allowed");
}

TEST_F(Rest, DiscoveryEndpoints) {
    auto stages = cli->Get("/api/v1/stages");
    ASSERT_TRUE(stages);
    const json s = json::parse(stages->body);
    ASSERT_EQ(s["stages"].size(), core::kStageCount);
    EXPECT_EQ(s["stages"][9]["name"], "final");

    const json scenes = json::parse(cli->Get("/api/v1/scenes")->body);
    EXPECT_EQ(scenes["scenes"], json({"default", "sponza"}));
    EXPECT_EQ(scenes["skies"], json({"default", "sunset"}));

    const json info = json::parse(cli->Get("/api/v1/info")->body);
    EXPECT_EQ(info["gl_renderer"], "fake");
    EXPECT_EQ(info["ws_port"], srv->port());
    EXPECT_EQ(info["ws_path"], "/api/v1/stream");
    EXPECT_EQ(info["limits"]["max_image_side"], 2048);
    EXPECT_EQ(info["limits"]["max_sessions"], 8);

    auto health = cli->Get("/api/v1/health");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 200);
    EXPECT_EQ(json::parse(health->body)["status"], "ok");
}

TEST_F(Rest, MetricsArePrometheusText) {
    ASSERT_EQ(render(R"({"width": 32, "height": 32, "stage": "normals"})")->status, 200);
    auto m = cli->Get("/metrics");
    ASSERT_TRUE(m);
    EXPECT_EQ(m->status, 200);
    EXPECT_NE(m->get_header_value("Content-Type").find("text/plain"), std::string::npos);
    for (const char* name :
         {"# TYPE bodhi_frames_rendered_total counter", "bodhi_frames_rendered_total 1",
          "bodhi_pass_gpu_seconds_sum{pass=\"normals\"}",
          "# TYPE bodhi_frame_gpu_seconds histogram",
          "bodhi_frame_gpu_seconds_bucket{le=\"+Inf\"} 1",
          "bodhi_encode_seconds_count{encoder=\"turbojpeg\"} 1", "bodhi_frame_readback_seconds_sum",
          "bodhi_bytes_sent_total", "bodhi_sessions 0", "bodhi_frames_dropped_total",
          "bodhi_frames_sent_total", "bodhi_build_info{version=", "process_resident_memory_bytes",
          "# TYPE bodhi_http_request_duration_seconds histogram"})
        EXPECT_NE(m->body.find(name), std::string::npos) << name << "\n" << m->body;
}

TEST_F(Rest, SessionsCreateReadPatchDelete) {
    auto created = cli->Post("/api/v1/sessions",
                             R"({"desc": {"width": 320, "height": 240}, "fps": 0, "refine_ms": 250})",
                             "application/json");
    ASSERT_TRUE(created);
    ASSERT_EQ(created->status, 201) << created->body;
    const json c = json::parse(created->body);
    const std::string id = c["id"];
    EXPECT_EQ(created->get_header_value("Location"), "/api/v1/sessions/" + id);
    EXPECT_EQ(c["desc"]["width"], 320);
    EXPECT_EQ(c["refine_ms"], 250.0);
    EXPECT_EQ(c["frames_refined"], 0);

    auto got = cli->Get("/api/v1/sessions/" + id);
    ASSERT_TRUE(got);
    EXPECT_EQ(got->status, 200);
    EXPECT_EQ(json::parse(got->body)["id"], id);

    auto patched = cli->Patch("/api/v1/sessions/" + id,
                              R"({"seq": 4, "desc": {"camera": {"fov_deg": 25}}})",
                              "application/json");
    ASSERT_TRUE(patched);
    ASSERT_EQ(patched->status, 200) << patched->body;
    const json p = json::parse(patched->body);
    EXPECT_EQ(p["desc"]["camera"]["fov_deg"], 25.0);
    EXPECT_EQ(p["desc"]["width"], 320) << "PATCH keeps what it does not name";
    EXPECT_EQ(p["input_seq"], 4);

    auto bad = cli->Patch("/api/v1/sessions/" + id, R"({"desc": {"camera": {"fov_deg": -5}}})",
                          "application/json");
    EXPECT_EQ(errorOf(bad, 400)["field"], "desc.camera.fov_deg");
    EXPECT_EQ(errorOf(cli->Patch("/api/v1/sessions/" + id, R"({"zoom": 1})", "application/json"),
                      400)["field"],
              "zoom");
    for (const char* body : {R"({"refine_ms": -1})", R"({"refine_ms": 1e6})",
                             R"({"refine_ms": "soon"})", R"({"fps": 500})"}) {
        const json e = errorOf(cli->Patch("/api/v1/sessions/" + id, body, "application/json"), 400);
        EXPECT_EQ(e["field"], json::parse(body).begin().key()) << body;
    }
    patched = cli->Patch("/api/v1/sessions/" + id, R"({"refine_ms": 0})", "application/json");
    ASSERT_EQ(patched->status, 200);
    EXPECT_EQ(json::parse(patched->body)["refine_ms"], 0.0);
    EXPECT_EQ(json::parse(patched->body)["desc"]["camera"]["fov_deg"], 25.0);

    const json list = json::parse(cli->Get("/api/v1/sessions")->body);
    EXPECT_EQ(list["sessions"].size(), 1u);

    auto del = cli->Delete("/api/v1/sessions/" + id);
    ASSERT_TRUE(del);
    EXPECT_EQ(del->status, 204);
    EXPECT_EQ(errorOf(cli->Get("/api/v1/sessions/" + id), 404)["code"], "unknown_session");
    EXPECT_EQ(errorOf(cli->Delete("/api/v1/sessions/" + id), 404)["code"], "unknown_session");
    EXPECT_EQ(errorOf(cli->Patch("/api/v1/sessions/nope", "{}", "application/json"), 404)["code"],
              "unknown_session");
}

TEST_F(Rest, OverTheSessionLimitIs503WithRetryAfter) {
    for (int i = 0; i < 8; ++i) ASSERT_EQ(cli->Post("/api/v1/sessions", "", "")->status, 201);
    auto r = cli->Post("/api/v1/sessions", "", "");
    EXPECT_EQ(errorOf(r, 503)["code"], "too_many_sessions");
    EXPECT_FALSE(r->get_header_value("Retry-After").empty());
}

TEST_F(Rest, TheFactoryAndEveryRenderRunOnTheOneRenderThread) {
    for (int i = 0; i < 3; ++i)
        ASSERT_EQ(render(R"({"width": 16, "height": 16, "exposure": )" + std::to_string(i + 1) +
                         "}")->status,
                  200);
    EXPECT_EQ(srv->probe->created, 1);
    std::lock_guard lock(srv->probe->mutex);
    EXPECT_EQ(srv->probe->threads, std::set<std::thread::id>{srv->server->renderThreadId()});
}

TEST_F(Rest, WithoutAWebClientTheIndexSaysSo) {
    auto r = cli->Get("/");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_NE(r->body.find("not built"), std::string::npos);
    EXPECT_EQ(cli->Get("/app.js")->status, 404);
}

TEST(RestStatic, ServesTheWebRootAndRefusesTraversal) {
    namespace fs = std::filesystem;
    const fs::path root = fs::temp_directory_path() / ("bodhi-web-" + std::to_string(::getpid()));
    fs::create_directories(root / "js");
    std::ofstream(root / "index.html") << "<h1>client</h1>";
    std::ofstream(root / "js" / "app.js") << "console.log(1)";
    std::ofstream(root.parent_path() / "bodhi-secret.txt") << "secret";
    auto cfg = test::testConfig();
    cfg.webRoot = root.string();
    test::TestServer srv(cfg);
    httplib::Client cli("127.0.0.1", srv.port());
    auto index = cli.Get("/");
    ASSERT_TRUE(index);
    EXPECT_EQ(index->body, "<h1>client</h1>");
    EXPECT_NE(index->get_header_value("Content-Type").find("text/html"), std::string::npos);
    auto js = cli.Get("/js/app.js");
    ASSERT_TRUE(js);
    EXPECT_EQ(js->status, 200);
    EXPECT_NE(js->get_header_value("Content-Type").find("javascript"), std::string::npos);
    for (const char* p : {"/../bodhi-secret.txt", "/js/../../bodhi-secret.txt",
                          "/%2e%2e/bodhi-secret.txt", "/js/..%2f..%2fbodhi-secret.txt"}) {
        auto r = cli.Get(p);
        ASSERT_TRUE(r) << p;
        EXPECT_EQ(r->status, 404) << p;
        EXPECT_EQ(r->body.find("secret"), std::string::npos) << p;
    }
    fs::remove_all(root);
    fs::remove(root.parent_path() / "bodhi-secret.txt");
}

TEST(ServeConfig, FlagsOverrideEnvironmentAndBadFlagsFail) {
    ::setenv("BODHI_PORT", "9001", 1);
    ::setenv("BODHI_MAX_SESSIONS", "3", 1);
    std::string error;
    bool help = false;
    {
        server::ServerConfig c;
        const char* argv[] = {"serve", "--port", "9002", "--gpu=1", "--scene", "sponza"};
        ASSERT_TRUE(app::parseServeArgs(6, const_cast<char**>(argv), c, error, help)) << error;
        EXPECT_EQ(c.port, 9002) << "flag beats environment";
        EXPECT_EQ(c.maxSessions, 3) << "environment beats default";
        EXPECT_EQ(c.gpu, 1);
        EXPECT_EQ(c.scene, "sponza");
        EXPECT_EQ(c.webRoot, server::defaultWebRoot(core::dataDir()));
    }
    ::unsetenv("BODHI_PORT");
    ::unsetenv("BODHI_MAX_SESSIONS");
    for (std::vector<const char*> argv :
         {std::vector<const char*>{"serve", "--bogus"}, {"serve", "--port"},
          {"serve", "--port", "70000"}, {"serve", "--max-size", "abc"}}) {
        server::ServerConfig c;
        EXPECT_FALSE(app::parseServeArgs(static_cast<int>(argv.size()),
                                            const_cast<char**>(argv.data()), c, error, help));
        EXPECT_FALSE(error.empty());
    }
    const char* bad[] = {"serve", "--nope"};
    testing::internal::CaptureStderr();
    EXPECT_EQ(app::serveMain(2, const_cast<char**>(bad), nullptr), 2);
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("usage"), std::string::npos);
}

// libx264 options are checked once every flag is read, with the preset given after them too,
// and a bad one is refused at start-up by its name (libx264 itself would only warn).
TEST(ServeConfig, X264OptionsAreCheckedAtStartUpWithTheFinalPreset) {
    std::string error;
    server::ServerConfig good;
    ASSERT_TRUE(parseServe({"--video-x264-params", "cabac=0", "--video-preset", "ultrafast"}, good,
                           error))
        << error;
    EXPECT_EQ(good.video.x264Params, "cabac=0");
    EXPECT_EQ(good.video.preset, "ultrafast");
    server::ServerConfig bad;
    EXPECT_FALSE(parseServe({"--video-x264-params", "nosuch=1"}, bad, error));
    EXPECT_NE(error.find("nosuch"), std::string::npos) << error;
}

TEST(ServeConfig, TheEconomyOptionsAreCheckedAfterTheStreamsOwnAndNoneTurnsThemOff) {
    std::string error;
    server::ServerConfig plain;
    ASSERT_TRUE(parseServe({"--video-economy-params", "none"}, plain, error)) << error;
    EXPECT_EQ(plain.video.economyParams, "");
    server::ServerConfig both;
    ASSERT_TRUE(parseServe(
        {"--video-x264-params", "aq-mode=0", "--video-economy-params", "cabac=0"}, both, error))
        << error;
    EXPECT_EQ(server::x264ParamsBehind(both.video), "aq-mode=0:cabac=0");
    server::ServerConfig bad;
    EXPECT_FALSE(parseServe({"--video-economy-params", "cabac=maybe"}, bad, error));
    EXPECT_NE(error.find("--video-economy-params"), std::string::npos) << error;
}

TEST(ServeConfig, ADataDirMovesOnlyItsOwnConfigsDefaults) {
    // --data-dir puts the web root and the quality=auto table under it, for that config alone: a
    // config parsed after it without the flag keeps the defaults.
    std::string error;
    bool help = false;
    const char* argv[] = {"serve", "--data-dir", "/opt/bodhi-data"};
    server::ServerConfig chosen;
    ASSERT_TRUE(app::parseServeArgs(3, const_cast<char**>(argv), chosen, error, help)) << error;
    EXPECT_EQ(chosen.webRoot, "/opt/bodhi-data/web");
    EXPECT_EQ(chosen.autoQualityFile, "/opt/bodhi-data/auto_default.json");
    server::ServerConfig plain;
    ASSERT_TRUE(app::parseServeArgs(1, const_cast<char**>(argv), plain, error, help)) << error;
    EXPECT_NE(plain.webRoot, chosen.webRoot);
    EXPECT_EQ(plain.webRoot, server::defaultWebRoot(core::dataDir()));
    EXPECT_EQ(plain.autoQualityFile, core::defaultAutoQualityPath(core::dataDir()));
}

TEST(ServeStart, AFactoryThatThrowsFailsStart) {
    auto cfg = test::testConfig();
    server::Server s(cfg,
                     [](const server::ServerConfig&) -> std::unique_ptr<core::FrameRenderer> {
                         throw std::runtime_error("no EGL device");
                     });
    EXPECT_THROW(s.start(), std::runtime_error);
}

TEST(RestEncoder, GpuJpegBytesAreServedAsTheyAreAndEveryLayerSaysSo) {
    test::FakeRenderer::Options o;
    o.gpuJpeg = true;
    test::TestServer srv(test::testConfig(), o);
    httplib::Client cli("127.0.0.1", srv.port());
    auto r = cli.Post("/api/v1/render", R"({"width": 64, "height": 32})", "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(r->get_header_value("X-Bodhi-Encoder"), "gpu_jpeg");
    EXPECT_EQ(codec::decodeJpeg({reinterpret_cast<const std::uint8_t*>(r->body.data()),
                                 r->body.size()}).width, 64);
    // A non-final stage has no GPU encoding: the CPU encoder takes it.
    auto depth = cli.Post("/api/v1/render", R"({"width": 64, "height": 32, "stage": "depth"})",
                          "application/json");
    ASSERT_TRUE(depth);
    EXPECT_EQ(depth->get_header_value("X-Bodhi-Encoder"), "turbojpeg");
    const json info = json::parse(cli.Get("/api/v1/info")->body);
    EXPECT_EQ(info["encoder"]["jpeg"], "gpu_jpeg");
    EXPECT_EQ(info["encoder"]["stages_encoded"]["gpu_jpeg"], 1);
    EXPECT_EQ(info["encoder"]["stages_encoded"]["turbojpeg"], 1);
    const std::string m = cli.Get("/metrics")->body;
    EXPECT_NE(m.find("bodhi_encoded_total{encoder=\"gpu_jpeg\"} 1"), std::string::npos) << m;
    EXPECT_NE(m.find("bodhi_encoded_total{encoder=\"turbojpeg\"} 1"), std::string::npos) << m;
}

// jpeg_chroma reaches whichever encoder makes the image: the renderer's GPU encoder for the
// final stage, TurboJPEG for the rest and for a server without the GPU encoder.
TEST(RestEncoder, JpegChromaReachesEveryEncoder) {
    for (bool gpu : {true, false}) {
        test::FakeRenderer::Options o;
        o.gpuJpeg = gpu;
        test::TestServer srv(test::testConfig(), o);
        httplib::Client cli("127.0.0.1", srv.port());
        for (const char* stage : {"final", "depth"})
            for (const char* chroma : {"420", "444"}) {
                const std::string body = std::string(R"({"width": 64, "height": 32, "stage": ")") +
                                         stage + R"(", "jpeg_chroma": ")" + chroma + R"("})";
                auto r = cli.Post("/api/v1/render", body, "application/json");
                ASSERT_TRUE(r);
                ASSERT_EQ(r->status, 200) << r->body;
                const auto facts = test::jpegFacts(
                    {reinterpret_cast<const std::uint8_t*>(r->body.data()), r->body.size()});
                EXPECT_EQ(facts.lumaSampling, std::string(chroma) == "444" ? 0x11 : 0x22)
                    << body << (gpu ? " (GPU encoder offered)" : "");
            }
        auto bad = cli.Post("/api/v1/render", R"({"jpeg_chroma": "422"})", "application/json");
        ASSERT_TRUE(bad);
        EXPECT_EQ(bad->status, 400);
        EXPECT_NE(bad->body.find("jpeg_chroma"), std::string::npos) << bad->body;
    }
}

TEST(RestEncoder, EncoderCpuKeepsTurboJpegEvenWhenTheRendererOffersTheGpu) {
    test::FakeRenderer::Options o;
    o.gpuJpeg = true;
    auto config = test::testConfig();
    config.gpuJpeg = false;
    test::TestServer srv(config, o);
    httplib::Client cli("127.0.0.1", srv.port());
    auto r = cli.Post("/api/v1/render", R"({"width": 64, "height": 32})", "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(r->get_header_value("X-Bodhi-Encoder"), "turbojpeg");
    const json info = json::parse(cli.Get("/api/v1/info")->body);
    EXPECT_EQ(info["encoder"]["jpeg"], "turbojpeg");
    EXPECT_TRUE(info["encoder"]["gpu_jpeg_available"].get<bool>());
}

TEST(RestEncoder, ARendererWithoutAGpuEncoderFallsBackToTurboJpeg) {
    test::TestServer srv;  // FakeRenderer offers no GPU encoder by default
    httplib::Client cli("127.0.0.1", srv.port());
    auto r = cli.Post("/api/v1/render", R"({"width": 48, "height": 32})", "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(r->get_header_value("X-Bodhi-Encoder"), "turbojpeg");
    const json info = json::parse(cli.Get("/api/v1/info")->body);
    EXPECT_EQ(info["encoder"]["jpeg"], "turbojpeg");
    EXPECT_FALSE(info["encoder"]["gpu_jpeg_available"].get<bool>());
    EXPECT_EQ(info["encoder"]["last_frame"], "turbojpeg");
}
