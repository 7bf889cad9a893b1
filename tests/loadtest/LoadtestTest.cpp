// `bodhi loadtest` against an in-process loopback server with FakeRenderer (fast, no GPU): the
// figures are sane, thresholds decide the exit code, only loopback or allowed hosts are targets.
// Also the server's --session-prefix, which the nginx deployment routes by.
#include <gtest/gtest.h>

#include <httplib.h>

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/LoadtestCommand.h"
#include "app/ServeCommand.h"
#include "loadtest/Loadtest.h"
#include "tests/server/TestServer.h"

namespace bodhi::test {
namespace {

namespace lt = bodhi::loadtest;

lt::Options quick(int port) {
    lt::Options o;
    o.url = "http://127.0.0.1:" + std::to_string(port);
    o.width = 64;
    o.height = 36;
    o.durationS = 1.5;
    o.warmupS = 0.3;
    o.progress = false;
    return o;
}

int command(std::vector<std::string> args) {
    args.insert(args.begin(), "loadtest");
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    testing::internal::CaptureStdout();
    testing::internal::CaptureStderr();
    const int rc = app::loadtestMain(static_cast<int>(argv.size()), argv.data());
    testing::internal::GetCapturedStdout();
    testing::internal::GetCapturedStderr();
    return rc;
}

FakeRenderer::Options slowish() {
    FakeRenderer::Options f;
    f.sleepMs = 4;  // a render cost, so latency is more than loopback noise
    return f;
}

TEST(Loadtest, PercentilesAreNearestRankAndOrdered) {
    std::vector<float> v;
    for (int i = 100; i >= 1; --i) v.push_back(static_cast<float>(i));
    const auto p = lt::percentiles(v);
    EXPECT_EQ(p.count, 100u);
    EXPECT_EQ(p.p50, 50);
    EXPECT_EQ(p.p95, 95);
    EXPECT_EQ(p.p99, 99);
    EXPECT_EQ(p.max, 100);
    std::vector<float> one{7.0f};
    const auto q = lt::percentiles(one);
    EXPECT_EQ(q.p50, 7);
    EXPECT_EQ(q.p99, 7);
    std::vector<float> none;
    EXPECT_EQ(lt::percentiles(none).count, 0u);
}

// Renders slower than the inputs come: the server merges inputs, and only the open-loop reading
// gives the merged ones (and the wait they had) a sample.
TEST(Loadtest, OpenLoopMeasuresEveryInputAndSplitsItOnTheServer) {
    FakeRenderer::Options f;
    f.sleepMs = 30;
    TestServer s(testConfig(), f);
    auto o = quick(s.port());
    o.inputHz = 60;
    o.durationS = 1.5;
    const auto closed = lt::run(o);
    o.openLoop = true;
    const auto open = lt::run(o);
    ASSERT_EQ(open.errors, 0u);
    ASSERT_GT(open.inputsSent, 40u);
    EXPECT_LT(closed.wsLatency.count, closed.inputsSent * 3 / 4) << "merged inputs: no sample";
    EXPECT_GE(open.wsLatency.count + 3, open.inputsSent) << "every input measured";
    EXPECT_GT(open.wsLatency.p50, closed.wsLatency.p50) << "the merged ones waited longer";
    ASSERT_GT(open.split.frames, 10u);
    EXPECT_GE(open.split.stage[std::size_t(protocol::PathMark::GpuDone)].p50, 25.0)
        << "the render's 30 ms is in its stage";
    EXPECT_GT(open.split.coverage, 0.5);
    EXPECT_LT(open.split.coverage, 1.05) << "the server's spans fit inside the client's";
}

namespace {
double processCpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace

// --spin: the client's I/O thread polls instead of sleeping (a core busy the whole run) and
// measures as it does otherwise. Its CPU is compared with the same run sleeping, in one test, so
// a loaded machine lowers both.
TEST(Loadtest, ASpinningClientKeepsItsThreadBusyAndMeasuresEveryInput) {
    FakeRenderer::Options f;
    f.sleepMs = 10;
    TestServer s(testConfig(), f);
    auto o = quick(s.port());
    o.openLoop = true;
    o.threads = 1;
    o.inputHz = 30;
    o.durationS = 1.0;
    auto cpuShare = [&](bool spin, lt::Report& r) {
        o.spin = spin;
        const double cpu0 = processCpuSeconds();
        const auto t0 = std::chrono::steady_clock::now();
        r = lt::run(o);
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return (processCpuSeconds() - cpu0) / wall;
    };
    lt::Report sleeping, spinning;
    const double asleep = cpuShare(false, sleeping), spun = cpuShare(true, spinning);
    ASSERT_EQ(spinning.errors, 0u);
    ASSERT_GT(spinning.inputsSent, 20u);
    EXPECT_GE(spinning.wsLatency.count + 3, spinning.inputsSent) << "every input measured";
    EXPECT_GT(spinning.split.frames, 10u);
    EXPECT_GT(spun, asleep + 0.3) << "the client thread spun: " << spun << " of a core against "
                                  << asleep << " sleeping";
}

// An H.264 run reads the server's encoder figures from /metrics: units, their encode time, and
// the streams' economy switches (none: one small stream never keeps the encoders busy).
TEST(Loadtest, AnH264RunReportsTheServersEncodeCostAndEconomySwitches) {
    TestServer s;
    auto o = quick(s.port());
    o.format = "h264";
    o.durationS = 1.0;
    const auto r = lt::run(o);
    ASSERT_EQ(r.errors, 0u);
    EXPECT_GT(r.videoUnits, 10);
    EXPECT_GT(r.videoEncodeS, 0.0);
    EXPECT_EQ(r.videoEconomySwitches, 0) << "read from /metrics (-1: not found)";
    std::ostringstream table;
    lt::printTable(table, r);
    EXPECT_NE(table.str().find("0 economy switches"), std::string::npos) << table.str();
}

TEST(Loadtest, SessionsReportSaneFigures) {
    TestServer s(testConfig(), slowish());
    auto o = quick(s.port());
    o.sessions = 3;
    o.inputHz = 40;
    o.rampS = 0.3;
    const auto r = lt::run(o);
    ASSERT_EQ(r.workers.size(), 3u);
    EXPECT_EQ(r.errors, 0u);
    EXPECT_FALSE(r.nothingWorked);
    EXPECT_TRUE(r.failures.empty());
    EXPECT_GT(r.wsFrames, 0u);
    EXPECT_GT(r.wsLatency.count, 0u);
    EXPECT_GT(r.wsLatency.p50, 0.0);
    EXPECT_LE(r.wsLatency.p50, r.wsLatency.p95);
    EXPECT_LE(r.wsLatency.p95, r.wsLatency.p99);
    EXPECT_LE(r.wsLatency.p99, r.wsLatency.max);
    EXPECT_GE(r.serverDroppedMetrics, 0) << "/metrics was readable";
    for (const auto& w : r.workers) {
        EXPECT_TRUE(w.connected);
        EXPECT_EQ(w.sessionId.size(), 16u) << "the hello's session id";
        // On-change mode: a frame per input at most, and most inputs get their own frame.
        EXPECT_GT(w.fps(), 10.0) << w.index;
        EXPECT_LE(w.fps(), o.inputHz * 1.2) << w.index;
        EXPECT_GT(w.inputsEchoed, w.inputsSent / 2) << w.index;
        EXPECT_GT(w.bytes, 0u);
        EXPECT_GE(w.serverDropped, 0) << "the stats reply came";
        EXPECT_LE(w.latency.p50, w.latency.p99);
        // From the upgrade request to the first frame: at least one 4 ms render, well under
        // the ramp and warm-up.
        EXPECT_GE(w.firstFrameMs, 4.0) << w.index;
        EXPECT_LT(w.firstFrameMs, 1000.0) << w.index;
    }
    EXPECT_EQ(r.firstFrame.count, 3u);
    EXPECT_LE(r.firstFrame.p50, r.firstFrame.max);
    EXPECT_GE(r.timeline.size(), 2u);
    httplib::Client http("127.0.0.1", s.port());
    const auto left = http.Get("/api/v1/sessions");
    ASSERT_TRUE(left);
    EXPECT_EQ(nlohmann::json::parse(left->body)["sessions"].size(), 0u)
        << "the sessions it created were deleted";
    const auto j = lt::toJson(r);
    EXPECT_EQ(j["sessions"].size(), 3u);
    EXPECT_EQ(j["aggregate"]["ws"]["frames"], r.wsFrames);
    EXPECT_EQ(j["aggregate"]["ws"]["first_frame_ms"]["count"], 3u);
    EXPECT_GE(j["sessions"][0]["first_frame_ms"].get<double>(), 4.0);
    EXPECT_TRUE(j["pass"].get<bool>());
}

TEST(Loadtest, InputToFrameLatencyIsNotOneInputPeriod) {
    // With Nagle on the server's sockets a frame's tail waited for the client's next input (or
    // its 40 ms delayed ACK) to carry an ACK: p50 was one input period (33 ms at 30 Hz) even
    // for a 0 ms render. TCP_NODELAY on accepted sockets (server/Listener.cpp) removes that.
    TestServer s;
    auto o = quick(s.port());
    o.inputHz = 30;
    o.width = 640;  // frames of ~10 KB: tiny ones slipped through Nagle and hid the delay
    o.height = 360;
    const auto r = lt::run(o);
    ASSERT_GT(r.wsLatency.count, 5u);
    EXPECT_LT(r.wsLatency.p50, 15.0) << "was 33.6 ms before TCP_NODELAY";
}

TEST(Loadtest, ContinuousStreamAndRestHammer) {
    TestServer s(testConfig(), slowish());
    auto o = quick(s.port());
    o.sessions = 1;
    o.inputHz = 5;
    o.streamFps = 40;
    o.restConcurrency = 2;
    const auto r = lt::run(o);
    EXPECT_EQ(r.errors, 0u);
    // Continuous mode: frames outnumber inputs.
    EXPECT_GT(r.wsFrames, 2 * r.inputsSent);
    EXPECT_GT(r.restOk, 0u);
    EXPECT_GT(r.restStatus.at(200), 0u);
    EXPECT_LE(r.restLatency.p50, r.restLatency.p95);
    EXPECT_LE(r.restLatency.p95, r.restLatency.p99);
    EXPECT_GT(r.restLatency.p50, 3.0) << "the 4 ms render: the frame cache did not answer";
}

TEST(Loadtest, ThresholdsDecideTheExitCode) {
    TestServer s(testConfig(), slowish());
    const std::string url = "http://127.0.0.1:" + std::to_string(s.port());
    const std::vector<std::string> base = {"--url",    url,     "--sessions", "2",
                                           "--size",   "64x36", "--duration", "1",
                                           "--warmup", "0.2",   "--quiet"};
    auto with = [&](std::vector<std::string> extra) {
        auto a = base;
        a.insert(a.end(), extra.begin(), extra.end());
        return a;
    };
    const auto dir =
        std::filesystem::temp_directory_path() / ("bodhi-lt-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const auto json = (dir / "r.json").string(), csv = (dir / "r.csv").string();
    EXPECT_EQ(command(with({"--min-fps", "1", "--max-p99-ms", "5000", "--max-errors", "0", "--json",
                            json, "--csv", csv})),
              0);
    std::ifstream jf(json);
    const auto j = nlohmann::json::parse(jf);
    EXPECT_TRUE(j["pass"].get<bool>());
    EXPECT_LE(j["aggregate"]["ws"]["latency_ms"]["p50"].get<double>(),
              j["aggregate"]["ws"]["latency_ms"]["p99"].get<double>());
    std::ifstream cf(csv);
    std::string header, row;
    std::getline(cf, header);
    EXPECT_EQ(header.rfind("kind,index,session,fps", 0), 0u);
    int rows = 0;
    while (std::getline(cf, row)) rows += row.rfind("ws,", 0) == 0;
    EXPECT_EQ(rows, 2);
    EXPECT_EQ(command(with({"--min-fps", "100000"})), 1);
    EXPECT_EQ(command(with({"--max-p99-ms", "0.0001"})), 1);
    const std::vector<std::string> restOnly = {"--url",      url,         "--rest",   "1",
                                               "--duration", "1",         "--warmup", "0",
                                               "--quiet",    "--min-fps", "100000"};
    EXPECT_EQ(command(restOnly), 1) << "REST only: --min-fps is on req/s";
    std::filesystem::remove_all(dir);
}

TEST(Loadtest, BadFlagsAndForeignHostsAreRefused) {
    EXPECT_EQ(command({"--sessions", "100000"}), 2) << "bounded count";
    EXPECT_EQ(command({"--duration", "99999"}), 2) << "bounded time";
    EXPECT_EQ(command({"--sessions", "0"}), 2) << "nothing to run";
    EXPECT_EQ(command({"--desc", R"({"camera":{"fov_deg":500}})"}), 2) << "checked like the server";
    EXPECT_EQ(command({"--url", "https://127.0.0.1:1"}), 2);
    EXPECT_EQ(command({"--url", "http://example.com:8080", "--duration", "1"}), 2);
    std::string error;
    lt::Options o;
    o.url = "http://10.1.2.3:8080";
    EXPECT_FALSE(lt::hostAllowed(o, error));
    EXPECT_NE(error.find("--allow-host"), std::string::npos);
    o.allowHosts = {"10.1.2.3"};
    EXPECT_TRUE(lt::hostAllowed(o, error));
    for (const char* u : {"http://localhost:1", "http://127.0.0.5:1", "http://[::1]:1"}) {
        o.url = u;
        o.allowHosts.clear();
        EXPECT_TRUE(lt::hostAllowed(o, error)) << u;
    }
}

TEST(Loadtest, AServerThatIsNotThereIsAnErrorNotAHang) {
    // A port nobody listens on: bind one, close it, point at it.
    int port = 0;
    {
        TestServer s;
        port = s.port();
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto o = quick(port);
    o.sessions = 2;
    o.restConcurrency = 1;
    const auto r = lt::run(o);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
    EXPECT_TRUE(r.nothingWorked);
    EXPECT_GE(r.errors, 3u);
    for (const auto& w : r.workers) EXPECT_FALSE(w.lastError.empty());
    EXPECT_EQ(command({"--url", o.url, "--duration", "0.5", "--warmup", "0", "--quiet"}), 3);
}

TEST(Loadtest, TooManySessionsIsReportedPerSession) {
    auto c = testConfig();
    c.maxSessions = 2;
    TestServer s(c, slowish());
    auto o = quick(s.port());
    o.sessions = 3;
    const auto r = lt::run(o);
    int refused = 0;
    for (const auto& w : r.workers)
        if (!w.connected) {
            ++refused;
            EXPECT_NE(w.lastError.find("503"), std::string::npos) << w.lastError;
        }
    EXPECT_EQ(refused, 1);
    EXPECT_GT(r.wsFrames, 0u);
}

// --- the server side of the nginx affinity: session ids carry the backend's tag ---------------

TEST(SessionPrefix, IdsCarryTheBackendTag) {
    auto c = testConfig();
    c.sessionPrefix = "b7";
    TestServer s(c);
    httplib::Client http("127.0.0.1", s.port());
    const auto res = http.Post("/api/v1/sessions", "{}", "application/json");
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 201);
    const std::string id = nlohmann::json::parse(res->body)["id"];
    EXPECT_EQ(id.rfind("b7-", 0), 0u) << id;
    EXPECT_EQ(id.size(), 3u + 16u);
    EXPECT_EQ(http.Get("/api/v1/sessions/" + id)->status, 200);
    // And sockets that create their own session.
    auto o = quick(s.port());
    o.socketSessions = true;
    const auto r = lt::run(o);
    ASSERT_EQ(r.workers.size(), 1u);
    EXPECT_EQ(r.workers[0].sessionId.rfind("b7-", 0), 0u) << r.workers[0].sessionId;
}

TEST(SessionPrefix, FlagIsChecked) {
    std::string error;
    bool help = false;
    {
        server::ServerConfig c;
        const char* argv[] = {"serve", "--session-prefix", "gpu_3"};
        ASSERT_TRUE(app::parseServeArgs(3, const_cast<char**>(argv), c, error, help)) << error;
        EXPECT_EQ(c.sessionPrefix, "gpu_3");
    }
    // '-' is the separator nginx splits on; '/' or '?' would break URLs.
    for (const char* bad : {"a-b", "a/b", "", "x?y", "0123456789012345678901234567890123"}) {
        server::ServerConfig c;
        const char* argv[] = {"serve", "--session-prefix", bad};
        EXPECT_FALSE(app::parseServeArgs(3, const_cast<char**>(argv), c, error, help)) << bad;
    }
}

}  // namespace
}  // namespace bodhi::test
