// Isolation between sessions: a flood or a non-reader on one socket changes another session's
// frame rate by < 5 %. A victim session streams at a fixed rate; the frames delivered to it in
// equal windows with the disturbance on (B) and off (A) are compared. Windows come in pairs, in
// ABBA order (a load drifting over the run biases neither side), each pair gives a ratio B/A,
// and the median of the ratios is held to the bound, so one window that a neighbour's compile
// on these two shared cores slowed cannot fail the test, and a real effect in every pair does.
//
// What the bound means: the victim asks for 50 fps of a render thread that can do ~200 (4 ms a
// frame), so with a fair scheduler it keeps its whole rate while the disturber takes the rest.
// Where the render thread is the bottleneck (llvmpipe at larger sizes), a second busy session
// halves everyone's share by design; what must hold there is that a flooder costs no more than
// one well-behaved busy session, which the input limit (--max-input-rate) and round robin give.
//
// Timing-sensitive: in bodhi_server_timing_tests, run serially by ctest.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <httplib.h>
#include <algorithm>
#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/TestServer.h"
#include "tests/server/WsClient.h"

using namespace bodhi;
using namespace bodhi::test;

namespace {

constexpr double kVictimFps = 50;
constexpr auto kWindow = 800ms;  // 40 frames: one frame more or less at a window's edge is 2.5 %
constexpr auto kSettle = 250ms;  // after a switch, before counting
constexpr int kPairs = 5;

// A masked client text frame (RFC 6455 5.2), payload < 64 KiB.
std::string clientTextFrame(const std::string& payload) {
    std::string f;
    f.push_back(static_cast<char>(0x81));
    const std::size_t n = payload.size();
    if (n < 126) {
        f.push_back(static_cast<char>(0x80 | n));
    } else {
        f.push_back(static_cast<char>(0x80 | 126));
        f.push_back(static_cast<char>(n >> 8));
        f.push_back(static_cast<char>(n & 0xff));
    }
    const char mask[4] = {0x11, 0x22, 0x44, 0x08};
    f.append(mask, 4);
    for (std::size_t i = 0; i < n; ++i) f.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
    return f;
}

// A WebSocket client on a bare socket that floods camera messages (~40,000 a second, what the
// issue measured from one client) while `flooding` is set, and reads and discards everything the
// server sends, so its own session keeps rendering as fast as the server lets it.
class Flooder {
public:
    /// `unpaced`: as fast as the socket takes them (the issue's 67,000 to 129,000 a second), with
    /// a small send buffer so a server that stops reading blocks it soon.
    explicit Flooder(int port, bool unpaced = false) : mUnpaced(unpaced) {
        mFd = ::socket(AF_INET, SOCK_STREAM, 0);
        if (unpaced) {
            const int sndbuf = 16384;
            ::setsockopt(mFd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
        }
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_port = htons(static_cast<std::uint16_t>(port));
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        if (::connect(mFd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return;
        const std::string upgrade =
            "GET /api/v1/stream HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
            "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
            "Sec-WebSocket-Version: 13\r\n\r\n";
        sendAll(upgrade);
        std::string head;
        char c;
        while (head.find("\r\n\r\n") == std::string::npos && ::recv(mFd, &c, 1, 0) == 1)
            head.push_back(c);
        mUpgraded = head.rfind("HTTP/1.1 101", 0) == 0;
        sendAll(clientTextFrame(R"({"type": "resize", "width": 32, "height": 32})"));
        for (int i = 0; i < kBatch; ++i)
            mBatch +=
                clientTextFrame(R"({"type": "camera", "seq": )" + std::to_string(i + 1) +
                                R"(, "camera": {"fov_deg": )" + std::to_string(20 + i % 90) + "}}");
        mReader = std::thread([this] {
            char buf[65536];
            while (::recv(mFd, buf, sizeof buf, 0) > 0) mReceived += 1;
        });
        mWriter = std::thread([this] {
            while (!mStop) {
                if (mFlooding) {
                    if (!sendAll(mBatch)) break;
                    mSent += kBatch;
                }
                // kBatch per 5 ms: 40,000 messages a second
                if (!mUnpaced || !mFlooding) std::this_thread::sleep_for(5ms);
            }
        });
    }
    ~Flooder() {
        mStop = true;
        // A reset, not a close: what the server has not read yet is dropped with the socket, and
        // a writer blocked on a full send buffer returns.
        const linger reset{1, 0};
        ::setsockopt(mFd, SOL_SOCKET, SO_LINGER, &reset, sizeof reset);
        ::shutdown(mFd, SHUT_RDWR);
        if (mWriter.joinable()) mWriter.join();
        if (mReader.joinable()) mReader.join();
        ::close(mFd);
    }
    bool upgraded() const { return mUpgraded; }
    void flood(bool on) { mFlooding = on; }
    std::uint64_t sent() const { return mSent; }
    /// One text message (not while flooding: the writer thread owns the socket then).
    void send(const std::string& text) { sendAll(clientTextFrame(text)); }

private:
    static constexpr int kBatch = 200;
    bool sendAll(const std::string& s) {
        for (std::size_t off = 0; off < s.size();) {
            const ssize_t n = ::send(mFd, s.data() + off, s.size() - off, MSG_NOSIGNAL);
            if (n <= 0) return false;
            off += static_cast<std::size_t>(n);
        }
        return true;
    }
    int mFd = -1;
    bool mUnpaced = false;
    bool mUpgraded = false;
    std::string mBatch;
    std::atomic<bool> mStop{false}, mFlooding{false};
    std::atomic<std::uint64_t> mSent{0}, mReceived{0};
    std::thread mReader, mWriter;
};

// Frames that arrive within `span` from now. Each read waits for the next frame without a short
// deadline (a timed-out read would end the Beast stream): the one that arrives after the span is
// consumed and not counted, at most one frame period into what comes next (a settle).
int countFrames(WsClient& ws, std::chrono::milliseconds span) {
    const auto end = std::chrono::steady_clock::now() + span;
    int frames = 0;
    for (;;) {
        if (!ws.frame(3000ms)) {
            ADD_FAILURE() << "the victim's stream stopped";
            return frames;
        }
        if (std::chrono::steady_clock::now() >= end) return frames;
        ++frames;
    }
}

struct Ratios {
    std::vector<double> ratios;
    std::string windows;  ///< "A/B" frame counts of every pair, for the failure message
    double median() {
        std::sort(ratios.begin(), ratios.end());
        return ratios[ratios.size() / 2];
    }
};

// Victim frames in B (disturbance on) over A (off) windows, kPairs pairs in ABBA order.
template <class On, class Off>
Ratios measure(WsClient& victim, On on, Off off) {
    Ratios r;
    for (int pair = 0; pair < kPairs; ++pair) {
        int a = 0, b = 0;
        for (const bool disturbed : {pair % 2 == 1, pair % 2 == 0}) {
            if (disturbed) {
                on();
            } else {
                off();
            }
            countFrames(victim, kSettle);
            (disturbed ? b : a) = countFrames(victim, kWindow);
        }
        r.ratios.push_back(a > 0 ? double(b) / a : 0.0);
        r.windows += " " + std::to_string(a) + "/" + std::to_string(b);
    }
    off();
    return r;
}

void startVictim(WsClient& victim, int port) {
    ASSERT_EQ(victim.connect(port, "/api/v1/stream"), 101);
    victim.send(R"({"type": "resize", "width": 32, "height": 32})");
    victim.send(R"({"type": "stream", "fps": )" + std::to_string(kVictimFps) + "}");
    ASSERT_TRUE(victim.frame());
}

std::uint64_t metric(int port, const std::string& name) {
    httplib::Client cli("127.0.0.1", port);
    const std::string body = cli.Get("/metrics")->body;
    const auto at = body.find("\n" + name + " ");
    return at == std::string::npos ? 0 : std::stoull(body.substr(at + name.size() + 2));
}

FakeRenderer::Options renderCost() {
    FakeRenderer::Options o;
    o.sleepMs = 4;  // ~200 frames a second on the render thread
    return o;
}

}  // namespace

TEST(Fairness, AnInputFloodOnOneSocketChangesAnotherSessionsFrameRateByUnderFivePercent) {
    TestServer srv(testConfig(), renderCost());
    WsClient victim;
    startVictim(victim, srv.port());
    Flooder flooder(srv.port());
    ASSERT_TRUE(flooder.upgraded());
    const auto renderedBefore = srv.server->stats().framesRendered;
    Ratios r = measure(
        victim, [&] { flooder.flood(true); }, [&] { flooder.flood(false); });
    const auto rendered = srv.server->stats().framesRendered - renderedBefore;
    const double median = r.median();
    RecordProperty("median_ratio", std::to_string(median));
    RecordProperty("windows_a_b", r.windows);
    RecordProperty("flood_sent", static_cast<int>(flooder.sent()));
    // The disturbance was real: tens of thousands of messages sent until TCP held the sender,
    // the server read its allowance of them (8 x the input rate), most coalesced, and the
    // flooder's session took render-thread time beside the victim's ~50 a second.
    EXPECT_GT(flooder.sent(), 20000u);
    EXPECT_GT(metric(srv.port(), "bodhi_ws_messages_coalesced_total"), 3000u);
    EXPECT_GT(rendered, static_cast<std::uint64_t>(2 * kVictimFps * kPairs * 2 * 1.05));
    EXPECT_GE(median, 0.95) << "A/B frames per window:" << r.windows;
    EXPECT_LE(median, 1.05) << "A/B frames per window:" << r.windows;
}

TEST(Fairness, ANonReaderOnOneSocketChangesAnotherSessionsFrameRateByUnderFivePercent) {
    FakeRenderer::Options o = renderCost();
    o.noise = true;  // ~200 KB frames at 256x256: the stalled socket fills at once
    TestServer srv(testConfig(), o);
    WsClient victim;
    startVictim(victim, srv.port());
    // Each B window gets a fresh non-reader (tiny receive buffer, big frames at 120 fps, never
    // reads), which is dropped with no close frame when the window ends.
    std::unique_ptr<WsClient> stalled;
    int stalledConnected = 0;
    Ratios r = measure(
        victim,
        [&] {
            stalled = std::make_unique<WsClient>();
            if (stalled->connect(srv.port(), "/api/v1/stream", 4096) != 101) return;
            ++stalledConnected;
            stalled->send(R"({"type": "patch", "width": 256, "height": 256})");
            stalled->send(R"({"type": "stream", "fps": 120})");
        },
        [&] { stalled.reset(); });
    const double median = r.median();
    RecordProperty("median_ratio", std::to_string(median));
    RecordProperty("windows_a_b", r.windows);
    EXPECT_EQ(stalledConnected, kPairs);
    EXPECT_GT(metric(srv.port(), "bodhi_ws_flight_pauses_total"), 0u) << "the non-readers stalled";
    EXPECT_GE(median, 0.95) << "A/B frames per window:" << r.windows;
    EXPECT_LE(median, 1.05) << "A/B frames per window:" << r.windows;
}

// A flooder against a busy well-behaved session, on a render thread that, like llvmpipe, needs
// the same cores as the I/O threads (FakeRenderer spins 4 ms of CPU a frame): a victim that wants
// the whole render thread (240 fps) shares it with either disturber. In A windows a second
// session streams at 240 fps and reads its frames; in B windows a fresh socket sends camera
// messages as fast as its socket takes them (and reads its frames), and is reset at the window's
// end. The victim's frames in B over A, median of ABBA pairs, must be at least 0.85: the flood
// costs the victim no more than the busy session does (both take the render thread's other
// half). And the server read no more of the flood than its read allowance: the rest waited in
// the kernel, and TCP held the sender.
TEST(Fairness, AnUnpacedInputFloodCostsTheOthersNoMoreThanABusySession) {
    FakeRenderer::Options o;
    o.spinCpuMs = 4;
    TestServer srv(testConfig(), o);
    WsClient victim;
    ASSERT_EQ(victim.connect(srv.port(), "/api/v1/stream"), 101);
    victim.send(R"({"type": "resize", "width": 32, "height": 32})");
    victim.send(R"({"type": "stream", "fps": 240})");
    ASSERT_TRUE(victim.frame());
    Flooder busy(srv.port());
    ASSERT_TRUE(busy.upgraded());
    std::unique_ptr<Flooder> flooder;
    std::uint64_t readBefore = 0, floodRead = 0, floodSent = 0;
    auto floodStart = std::chrono::steady_clock::now();
    double floodSeconds = 0.0;
    int floods = 0;
    Ratios r = measure(
        victim,
        [&] {
            busy.send(R"({"type": "stream", "fps": 0})");
            readBefore = metric(srv.port(), "bodhi_ws_messages_total");
            floodStart = std::chrono::steady_clock::now();
            flooder = std::make_unique<Flooder>(srv.port(), true);
            if (!flooder->upgraded()) return;
            ++floods;
            flooder->flood(true);
        },
        [&] {
            if (flooder) {
                flooder->flood(false);
                floodSent += flooder->sent();
                flooder.reset();
                floodSeconds +=
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - floodStart)
                        .count();
                floodRead += metric(srv.port(), "bodhi_ws_messages_total") - readBefore;
            }
            busy.send(R"({"type": "stream", "fps": 240})");
        });
    const double median = r.median();
    RecordProperty("median_ratio", std::to_string(median));
    RecordProperty("windows_a_b", r.windows);
    RecordProperty("flood_sent", static_cast<int>(floodSent));
    RecordProperty("flood_read", static_cast<int>(floodRead));
    EXPECT_EQ(floods, kPairs);
    // Each flooding socket starts with one second's burst, then reads at the allowance; the
    // slack covers the busy socket's and the victim's few messages.
    const double readRate = double(srv.server->config().maxInputRate) * server::kInputReadFactor;
    EXPECT_LE(double(floodRead), readRate * (floodSeconds + floods) + 100)
        << floodRead << " of " << floodSent << " messages read in " << floodSeconds << " s";
    EXPECT_GT(floodSent, floodRead) << "the flooders sent more than was read";
    EXPECT_GE(median, 0.85) << "busy/flood victim frames per window:" << r.windows;
}
