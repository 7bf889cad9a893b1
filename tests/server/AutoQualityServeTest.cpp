// quality=auto: the table (core/AutoQualityTable.h) and its use through REST and the stream,
// against a FakeRenderer that records the desc it was given.
#include <gtest/gtest.h>

#include <httplib.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "app/ServeCommand.h"
#include "core/Paths.h"
#include "protocol/AutoQualityJson.h"
#include "protocol/Json.h"
#include "tests/server/TestServer.h"
#include "tests/server/WsClient.h"

using namespace bodhi;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// The shape `bodhi quality` writes. The "as-default" entry comes first to show that "asked" wins.
const char* kTable = R"([
  {"scene": "default", "target": "as-default", "jpeg_quality": 90, "resolution_scale": 1.0,
   "quality": {"shadow_map_size": 4096, "poisson_taps": 16, "bleed_reduction": 0.5,
               "ssao_samples": 32, "ssao_radius": 0.35, "ssao_blur_taps": 4}},
  {"scene": "default", "target": "asked", "jpeg_quality": 77, "resolution_scale": 1.0,
   "met_all": true, "notes": ["ignored"],
   "quality": {"shadow_map_size": 1024, "poisson_taps": 16, "bleed_reduction": 0.1,
               "ssao_samples": 8, "ssao_radius": 0.35, "ssao_blur_taps": 4}}
])";

// Two sizes of one scene and target, as `bodhi quality --sizes 64x32,512x256` writes them, plus
// an "as-default" entry that must never be taken while "asked" ones exist.
const char* kSizedTable = R"([
  {"scene": "default", "target": "as-default", "width": 128, "height": 64, "jpeg_quality": 99,
   "quality": {"shadow_map_size": 4096}},
  {"scene": "default", "target": "asked", "width": 64, "height": 32, "jpeg_quality": 70,
   "quality": {"shadow_map_size": 512, "ssao_samples": 8}},
  {"scene": "default", "target": "asked", "width": 512, "height": 256, "jpeg_quality": 90,
   "quality": {"shadow_map_size": 2048, "ssao_samples": 24}}
])";

fs::path writeTable(const std::string& name, const std::string& text) {
    const fs::path p =
        fs::temp_directory_path() / ("bodhi-auto-" + std::to_string(::getpid()) + "-" + name);
    std::ofstream(p) << text;
    return p;
}

server::ServerConfig configWith(const std::string& table) {
    auto c = test::testConfig();
    c.autoQualityFile = table;
    return c;
}

class AutoQualityRest : public ::testing::Test {
protected:
    void SetUp() override {
        table = writeTable("table.json", kTable);
        srv = std::make_unique<test::TestServer>(configWith(table.string()));
        cli = std::make_unique<httplib::Client>("127.0.0.1", srv->port());
        cli->set_read_timeout(10, 0);
    }
    void TearDown() override { fs::remove(table); }
    httplib::Result render(const std::string& body) {
        return cli->Post("/api/v1/render", body, "application/json");
    }
    static json errorOf(const httplib::Result& r, int status) {
        EXPECT_TRUE(r);
        if (!r) return {};
        EXPECT_EQ(r->status, status) << r->body;
        const json j = json::parse(r->body, nullptr, false);
        EXPECT_TRUE(j.is_object() && j.contains("error")) << r->body;
        return j.is_object() && j.contains("error") ? j["error"] : json{};
    }

    fs::path table;
    std::unique_ptr<test::TestServer> srv;
    std::unique_ptr<httplib::Client> cli;
};

}  // namespace

TEST(AutoQualityTable, PicksTheAskedEntryAndAppliesItsKnobs) {
    const auto t = protocol::autoQualityTableFromJson(json::parse(kTable), "test");
    ASSERT_TRUE(t.loaded());
    ASSERT_EQ(t.entries().size(), 2u);
    const auto* e = t.find("default");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->target, "asked");
    EXPECT_EQ(t.find("sponza"), nullptr);

    core::FrameDesc d = protocol::parseFrameDesc(R"({"quality": "auto", "width": 64})");
    EXPECT_EQ(t.apply(d), e);
    EXPECT_TRUE(d.autoQuality);
    EXPECT_EQ(d.quality.shadowMapSize, 1024);
    EXPECT_EQ(d.quality.ssaoSamples, 8);
    EXPECT_EQ(d.quality.ssaoBlurTaps, 4);
    EXPECT_FLOAT_EQ(d.quality.bleedReduction, 0.1f);
    EXPECT_EQ(d.quality.poissonRadius, core::Quality{}.poissonRadius) << "unnamed knob";
    EXPECT_EQ(d.jpegQuality, 77);
    EXPECT_EQ(d.width, 64) << "only quality and jpeg_quality change";

    core::FrameDesc plain;
    plain.quality.shadowMapSize = 512;
    EXPECT_EQ(t.apply(plain), nullptr);
    EXPECT_EQ(plain.quality.shadowMapSize, 512) << "a non-auto desc is left alone";

    // A scene without its own entry gets the default scene's, and the note says so.
    core::FrameDesc other = protocol::parseFrameDesc(R"({"quality": "auto"})");
    other.scene = "sponza";
    EXPECT_EQ(t.apply(other), e);
    EXPECT_EQ(other.quality.shadowMapSize, 1024);
    EXPECT_NE(t.fallbackNote("sponza").find("sponza"), std::string::npos);
    EXPECT_EQ(t.fallbackNote("default"), "");

    // A table without a default entry still refuses a scene it lacks.
    const auto onlySponza = protocol::autoQualityTableFromJson(
        json::parse(R"([{"scene": "sponza", "quality": {"shadow_map_size": 512}}])"), "test");
    core::FrameDesc d2 = protocol::parseFrameDesc(R"({"quality": "auto"})");
    try {
        onlySponza.apply(d2);
        FAIL();
    } catch (const core::ValidationError& v) {
        EXPECT_EQ(v.field, "quality");
        EXPECT_NE(std::string(v.what()).find("bodhi quality"), std::string::npos) << v.what();
    }
}

TEST(AutoQualityTable, TwoSizesGetTheEntryMeasuredNearestTheirSize) {
    const auto t = protocol::autoQualityTableFromJson(json::parse(kSizedTable), "test");
    const auto& small = t.entries()[1];
    const auto& large = t.entries()[2];
    ASSERT_EQ(small.width, 64);
    ASSERT_EQ(large.height, 256);
    auto chosen = [&](int w, int h) {
        core::FrameDesc d = protocol::parseFrameDesc(R"({"quality": "auto"})");
        d.width = w;
        d.height = h;
        return t.apply(d);
    };
    EXPECT_EQ(chosen(64, 32), &small);
    EXPECT_EQ(chosen(512, 256), &large);
    EXPECT_EQ(chosen(16, 16), &small) << "below every measured size: the smallest";
    EXPECT_EQ(chosen(2048, 1024), &large) << "above: the largest";
    // Nearest in pixel count on a log scale: 160x80 is 6.25x 64x32 but 1/10.2 of 512x256.
    EXPECT_EQ(chosen(160, 80), &small);
    EXPECT_EQ(chosen(200, 100), &large);
    EXPECT_EQ(chosen(128, 128), &large) << "the same ratio from both: the larger size";
    core::FrameDesc d = protocol::parseFrameDesc(R"({"quality": "auto"})");
    d.width = 512;
    d.height = 256;
    t.apply(d);
    EXPECT_EQ(d.quality.shadowMapSize, 2048);
    EXPECT_EQ(d.quality.ssaoSamples, 24);
    EXPECT_EQ(d.jpegQuality, 90);
    EXPECT_EQ(core::measuredSize(large), "512x256");
    // A scene without entries takes the default scene's, by its own size too.
    EXPECT_EQ(t.entryFor("sponza", 64, 32), &small);
    EXPECT_EQ(t.entryFor("sponza", 512, 256), &large);
}

TEST(AutoQualityTable, AnEntryWithoutASizeCountsAsMeasuredAtTheSweepDefault) {
    // kTable has no sizes (tables from before they were written): one entry serves every size.
    const auto old = protocol::autoQualityTableFromJson(json::parse(kTable), "test");
    const auto& asked = old.entries()[1];
    EXPECT_EQ(asked.width, core::kUnsizedEntryWidth);
    EXPECT_EQ(asked.height, core::kUnsizedEntryHeight);
    EXPECT_EQ(old.entryFor("default", 1920, 1080), &asked);
    EXPECT_EQ(old.entryFor("default", 16, 16), &asked);
    // Mixed with a sized entry, it competes as 320x180.
    const auto mixed = protocol::autoQualityTableFromJson(
        json::parse(R"([{"scene": "default", "quality": {"shadow_map_size": 512}},
                        {"scene": "default", "width": 1280, "height": 720,
                         "quality": {"shadow_map_size": 2048}}])"),
        "test");
    EXPECT_EQ(mixed.entryFor("default", 320, 180)->quality.shadowMapSize, 512);
    EXPECT_EQ(mixed.entryFor("default", 1280, 720)->quality.shadowMapSize, 2048);
}

TEST(AutoQualityTable, BadOrMissingFilesAreNotLoadedAndSayWhy) {
    const auto missing = protocol::loadAutoQualityTable("/nonexistent/bodhi-auto.json");
    EXPECT_FALSE(missing.loaded());
    EXPECT_NE(missing.error().find("/nonexistent/bodhi-auto.json"), std::string::npos);
    core::FrameDesc d = protocol::parseFrameDesc(R"({"quality": "auto"})");
    EXPECT_THROW(missing.check(d), core::AutoQualityUnavailable);
    EXPECT_NO_THROW(missing.check(core::FrameDesc{})) << "non-auto descs need no table";

    for (const char* text :
         {R"([{"scene": "default", "quality": {"shadow_map_size": 10}}])",      // out of range
          R"([{"scene": "default", "quality": {"turbo": 1}}])",                 // unknown knob
          R"([{"quality": {}}])",                                               // no scene
          R"([{"scene": "default"}])",                                          // no quality
          R"([{"scene": "default", "width": 640, "quality": {}}])",             // width alone
          R"([{"scene": "default", "width": 8, "height": 8, "quality": {}}])",  // size range
          R"([{"scene": "default", "width": "640", "height": 360, "quality": {}}])", R"([])",
          R"({"scene": )"}) {
        const auto p = writeTable("bad.json", text);
        const auto t = protocol::loadAutoQualityTable(p.string());
        EXPECT_FALSE(t.loaded()) << text;
        EXPECT_FALSE(t.error().empty()) << text;
        fs::remove(p);
    }
}

TEST(AutoQualityTable, TheCompiledInDefaultTableCoversTheDefaultScene) {
    // accuracy/auto_default.json as `bodhi quality` wrote it: its values may change on a rerun.
    const auto t =
        protocol::loadAutoQualityTable(core::defaultAutoQualityPath(core::dataDir()));
    ASSERT_TRUE(t.loaded()) << t.error();
    const auto* e = t.find("default");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->target, "asked");
}

TEST_F(AutoQualityRest, RenderAppliesTheTableAndSaysSoInHeaders) {
    auto r = render(R"({"width": 64, "height": 32, "quality": "auto"})");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    EXPECT_EQ(r->get_header_value("X-Bodhi-Quality"), "auto");
    const std::string settings = r->get_header_value("X-Bodhi-Quality-Settings");
    EXPECT_NE(settings.find("shadow_map_size=1024"), std::string::npos) << settings;
    EXPECT_NE(settings.find("ssao_samples=8"), std::string::npos) << settings;
    EXPECT_NE(settings.find("jpeg_quality=77"), std::string::npos) << settings;

    const core::FrameDesc got = srv->probe->last();
    EXPECT_TRUE(got.autoQuality);
    EXPECT_EQ(got.quality.shadowMapSize, 1024);
    EXPECT_EQ(got.quality.poissonTaps, 16);
    EXPECT_EQ(got.quality.ssaoSamples, 8);
    EXPECT_EQ(got.quality.ssaoBlurTaps, 4);
    EXPECT_EQ(got.jpegQuality, 77);

    // The same knobs asked for explicitly: a different desc, so a different ETag.
    auto x = render(R"({"width": 64, "height": 32, "jpeg_quality": 77, "quality":
        {"shadow_map_size": 1024, "poisson_taps": 16, "bleed_reduction": 0.1,
         "ssao_samples": 8, "ssao_blur_taps": 4}})");
    ASSERT_TRUE(x);
    ASSERT_EQ(x->status, 200) << x->body;
    EXPECT_EQ(x->get_header_value("X-Bodhi-Quality"), "request");
    EXPECT_NE(x->get_header_value("ETag"), r->get_header_value("ETag"));

    // Repeated: a cache hit that still says what it was rendered with.
    auto again = render(R"({"width": 64, "height": 32, "quality": "auto"})");
    ASSERT_TRUE(again);
    EXPECT_EQ(again->get_header_value("X-Bodhi-Cache"), "hit");
    EXPECT_EQ(again->get_header_value("ETag"), r->get_header_value("ETag"));
    EXPECT_EQ(again->get_header_value("X-Bodhi-Quality-Settings"), settings);
}

TEST(AutoQualityServe, QualitySettingsFollowTheFrameSize) {
    const auto table = writeTable("sized.json", kSizedTable);
    {
        test::TestServer srv(configWith(table.string()));
        httplib::Client cli("127.0.0.1", srv.port());
        cli.set_read_timeout(10, 0);
        auto render = [&](int w, int h) {
            return cli.Post("/api/v1/render",
                            R"({"quality": "auto", "width": )" + std::to_string(w) +
                                R"(, "height": )" + std::to_string(h) + "}",
                            "application/json");
        };
        auto small = render(64, 32);
        ASSERT_TRUE(small);
        ASSERT_EQ(small->status, 200) << small->body;
        EXPECT_EQ(small->get_header_value("X-Bodhi-Quality-Settings"),
                  "shadow_map_size=512,poisson_taps=12,bleed_reduction=0.3,shadow_filter=vsm,"
                  "evsm_exponent=40,ssao_samples=8,ssao_radius=0.35,ssao_blur_taps=16,"
                  "ssao_method=gtao,sky_occlusion_directions=64,sky_occlusion_size=512,"
                  "sky_occlusion_scale=2,"
                  "supersample=1,jpeg_quality=70");
        EXPECT_EQ(small->get_header_value("X-Bodhi-Quality-Measured-Size"), "64x32");
        EXPECT_EQ(srv.probe->last().quality.shadowMapSize, 512);

        auto large = render(480, 270);
        ASSERT_TRUE(large);
        ASSERT_EQ(large->status, 200) << large->body;
        const std::string settings = large->get_header_value("X-Bodhi-Quality-Settings");
        EXPECT_NE(settings.find("shadow_map_size=2048"), std::string::npos) << settings;
        EXPECT_NE(settings.find("ssao_samples=24"), std::string::npos) << settings;
        EXPECT_NE(settings.find("jpeg_quality=90"), std::string::npos) << settings;
        EXPECT_EQ(large->get_header_value("X-Bodhi-Quality-Measured-Size"), "512x256");
        EXPECT_EQ(srv.probe->last().quality.ssaoSamples, 24);
        EXPECT_NE(large->get_header_value("ETag"), small->get_header_value("ETag"));

        // A frame that asked for its knobs carries no measured size.
        auto plain =
            cli.Post("/api/v1/render", R"({"width": 64, "height": 32})", "application/json");
        ASSERT_TRUE(plain);
        EXPECT_FALSE(plain->has_header("X-Bodhi-Quality-Measured-Size"));

        const json info = json::parse(cli.Get("/api/v1/info")->body);
        EXPECT_EQ(info["auto_quality"]["sizes"]["default"],
                  json::array({"128x64", "64x32", "512x256"}));
    }
    fs::remove(table);
}

TEST_F(AutoQualityRest, ASceneWithoutATableEntryFallsBackToTheDefaultScenesAndSaysSo) {
    auto r = render(R"({"scene": "sponza", "quality": "auto", "width": 32, "height": 32})");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_EQ(r->get_header_value("X-Bodhi-Quality"), "auto");
    EXPECT_NE(r->get_header_value("X-Bodhi-Quality-Note").find("sponza"), std::string::npos);
    EXPECT_NE(r->get_header_value("X-Bodhi-Quality-Settings").find("shadow_map_size=1024"),
              std::string::npos)
        << "the default scene's entry";
    auto own = render(R"({"quality": "auto", "width": 32, "height": 32})");
    EXPECT_EQ(own->get_header_value("X-Bodhi-Quality-Note"), "");
    EXPECT_EQ(errorOf(render(R"({"quality": "best"})"), 400)["field"], "quality");
    EXPECT_EQ(render(R"({"scene": "sponza", "width": 32, "height": 32})")->status, 200);
}

TEST_F(AutoQualityRest, SessionsKeepAutoAndRenderWithTheTable) {
    auto created =
        cli->Post("/api/v1/sessions", R"({"desc": {"quality": "auto"}})", "application/json");
    ASSERT_TRUE(created);
    ASSERT_EQ(created->status, 201) << created->body;
    const json c = json::parse(created->body);
    EXPECT_EQ(c["desc"]["quality"], "auto");
    const std::string id = c["id"];

    // A scene without its own entry keeps auto, with the default scene's choice.
    auto moved = cli->Patch("/api/v1/sessions/" + id, R"({"desc": {"scene": "sponza"}})",
                            "application/json");
    ASSERT_TRUE(moved);
    EXPECT_EQ(moved->status, 200) << moved->body;

    // A watcher makes the session render: the renderer gets the table's knobs.
    test::WsClient ws;
    ASSERT_EQ(ws.connect(srv->port(), "/api/v1/stream?session=" + id), 101);
    ws.send(R"({"type": "resize", "seq": 1, "width": 48, "height": 32})");
    auto f = ws.frameFor(1);
    ASSERT_TRUE(f);
    EXPECT_EQ(srv->probe->last().quality.shadowMapSize, 1024);
    EXPECT_EQ(srv->probe->last().jpegQuality, 77);
    // ...and the frame is encoded (TurboJPEG here: the fake renderer offers no GPU encoder) at
    // the table's JPEG quality, not the one the session's desc held before the table applied.
    EXPECT_EQ(test::jpegFacts(f->payload()).lumaQuant0, codec::jpeg::lumaQuant(77)[0]);

    // A quality object turns auto off again; the stored desc says so.
    ws.send(R"({"type": "quality", "seq": 2, "quality": {"shadow_map_size": 256}})");
    f = ws.frameFor(2);
    ASSERT_TRUE(f);
    EXPECT_FALSE(srv->probe->last().autoQuality);
    EXPECT_EQ(srv->probe->last().quality.shadowMapSize, 256);
    const json s = json::parse(cli->Get("/api/v1/sessions/" + id)->body);
    EXPECT_EQ(s["desc"]["quality"]["shadow_map_size"], 256);
}

TEST(AutoQualityServe, WithoutATableTheServerStartsAndAutoIs503) {
    test::TestServer srv(configWith("/nonexistent/bodhi-auto.json"));
    httplib::Client cli("127.0.0.1", srv.port());
    auto r = cli.Post("/api/v1/render", R"({"quality": "auto"})", "application/json");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 503) << r->body;
    const json e = json::parse(r->body)["error"];
    EXPECT_EQ(e["code"], "auto_quality_unavailable");
    EXPECT_EQ(e["field"], "quality");
    EXPECT_NE(e["message"].get<std::string>().find("bodhi quality"), std::string::npos);
    EXPECT_EQ(
        cli.Post("/api/v1/render", R"({"width": 32, "height": 32})", "application/json")->status,
        200);
    const json info = json::parse(cli.Get("/api/v1/info")->body);
    EXPECT_FALSE(info["auto_quality"]["loaded"].get<bool>());
}

TEST(AutoQualityServe, InfoListsTheTableAndTheFlagSetsIt) {
    const auto table = writeTable("info.json", kTable);
    {
        test::TestServer srv(configWith(table.string()));
        httplib::Client cli("127.0.0.1", srv.port());
        const json info = json::parse(cli.Get("/api/v1/info")->body);
        EXPECT_TRUE(info["auto_quality"]["loaded"].get<bool>());
        EXPECT_EQ(info["auto_quality"]["scenes"], json::array({"default"}));
        EXPECT_EQ(info["auto_quality"]["source"], table.string());
    }
    fs::remove(table);

    std::string error;
    bool help = false;
    server::ServerConfig c;
    const char* argv[] = {"serve", "--auto-quality", "/tmp/x.json"};
    ASSERT_TRUE(app::parseServeArgs(3, const_cast<char**>(argv), c, error, help)) << error;
    EXPECT_EQ(c.autoQualityFile, "/tmp/x.json");
    server::ServerConfig d;
    ASSERT_TRUE(app::parseServeArgs(1, const_cast<char**>(argv), d, error, help)) << error;
    EXPECT_EQ(d.autoQualityFile, core::defaultAutoQualityPath(core::dataDir()));
}
