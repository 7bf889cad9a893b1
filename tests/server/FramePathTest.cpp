// How a session frame reaches the client: a frame of the GPU renderer's real size (400 KB of
// JPEG at 1080p, from FakeRenderer's ready-made JPEG) leaves in full-size TCP segments, and each
// frame's header and /metrics split the way of the input it echoes (protocol::PathMark).
#include <gtest/gtest.h>

#include <httplib.h>

#include <string>
#include <thread>

#include <boost/asio/write.hpp>

#include "server/StampedStream.h"
#include "server/TcpInfo.h"
#include "tests/server/TestServer.h"
#include "tests/server/WsClient.h"

using namespace bodhi;
using namespace bodhi::test;

namespace {

FakeRenderer::Options realSizeFrames() {
    FakeRenderer::Options o;
    o.gpuJpeg = true;
    o.jpegKb = 400;
    return o;
}

void sendCamera(WsClient& ws, std::uint64_t seq) {
    ws.send(R"({"type": "camera", "seq": )" + std::to_string(seq) + R"(, "camera": {"eye": [)" +
            std::to_string(1.0 + 0.01 * double(seq)) + ", 1, 2]}}");
}

/// Whether this kernel stamps what a TCP socket receives (a StampedStream over loopback; the
/// kernel starts stamping a moment after the first socket asks).
bool kernelStampsTcp() {
    boost::asio::io_context io;
    boost::asio::ip::tcp::acceptor acceptor(io, {boost::asio::ip::address_v4::loopback(), 0});
    server::enableReceiveTimestamps(acceptor.native_handle());
    boost::asio::ip::tcp::socket client(io);
    client.connect(acceptor.local_endpoint());
    server::StampedStream s(boost::beast::tcp_stream(acceptor.accept()));
    for (int i = 0; i < 20 && !s.lastArrival(); ++i) {
        boost::asio::write(client, boost::asio::buffer(std::string("x")));
        char c = 0;
        io.restart();
        s.async_read_some(boost::asio::buffer(&c, 1), [](boost::beast::error_code, std::size_t) {});
        io.run();
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return s.lastArrival().has_value();
}

}  // namespace

// A 400 KB frame written as Beast's default 4 KB WebSocket fragments went out as dozens of
// small segments, each a write of its own; the congestion window counts segments, so the frame
// needed many windows of acknowledgements to leave, and waited on each one the client delayed.
TEST(FramePath, ARealSizeFrameLeavesInFullSizeSegments) {
    TestServer srv(testConfig(), realSizeFrames());
    WsClient ws;
    ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream"), 101);
    ws.send(R"({"type": "resize", "seq": 1, "width": 1920, "height": 1080})");
    auto first = ws.frameFor(1, 10000ms);
    ASSERT_TRUE(first) << (ws.texts.empty() ? std::string("no text") : ws.texts.back().dump());
    ASSERT_GT(first->header.payloadSize, 300'000u) << "frames of the real size";
    constexpr std::uint64_t kInputs = 12;
    for (std::uint64_t seq = 2; seq < 2 + kInputs; ++seq) {
        sendCamera(ws, seq);
        ASSERT_TRUE(ws.frameFor(seq)) << "no frame for input " << seq;
        std::this_thread::sleep_for(10ms);
    }
    const auto got = server::tcpReceived(ws.nativeSocket());
    if (!got) GTEST_SKIP() << "the kernel's TCP_INFO has no segment counts";
    ASSERT_GT(got->dataSegments, 0u);
    const double bytesPerSegment = double(got->bytes) / got->dataSegments;
    // Loopback's MSS is 64 KB: a frame handed over whole leaves in segments of tens of KB (the
    // 4 KB fragments averaged under 10 KB, coalesced only where the kernel corked them).
    EXPECT_GT(bytesPerSegment, 24'000.0)
        << got->dataSegments << " data segments for " << got->bytes << " bytes";
}

TEST(FramePath, HeadersAndMetricsSplitTheWayOfEachInput) {
    TestServer srv(testConfig(), realSizeFrames());
    WsClient ws;
    ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream"), 101);
    ws.send(R"({"type": "resize", "seq": 1, "width": 640, "height": 360})");
    ASSERT_TRUE(ws.frameFor(1));
    constexpr std::uint64_t kInputs = 6;
    std::uint32_t prevWrites = 0;
    for (std::uint64_t seq = 2; seq < 2 + kInputs; ++seq) {
        sendCamera(ws, seq);
        auto f = ws.frameFor(seq);
        ASSERT_TRUE(f);
        ASSERT_EQ(f->header.inputSeq, seq);
        std::uint32_t last = 0;
        for (std::size_t i = 0; i < protocol::kHeaderPathMarks; ++i) {
            const auto us = f->header.pathUs[i];
            ASSERT_NE(us, protocol::kNoPath) << protocol::kPathMarkNames[i];
            EXPECT_GE(us, last) << protocol::kPathMarkNames[i] << ": marks come in order";
            last = us;
        }
        EXPECT_LT(last, 5'000'000u) << "microseconds since the read, not a clock";
        prevWrites += f->header.prevWriteUs > 0;
    }
    EXPECT_GE(prevWrites, kInputs - 1) << "every frame after the first says the last one's write";

    httplib::Client http("127.0.0.1", srv.port());
    auto res = http.Get("/metrics");
    ASSERT_TRUE(res);
    const std::string& m = res->body;
    for (const auto name : protocol::kPathMarkNames)
        EXPECT_NE(m.find("bodhi_input_stage_seconds_count{stage=\"" + std::string(name) + "\"}"),
                  std::string::npos)
            << name;
    const auto at = m.find("bodhi_input_to_socket_seconds_count ");
    ASSERT_NE(at, std::string::npos);
    EXPECT_GE(std::stoul(m.substr(at + 36)), kInputs) << "one sample per input a frame echoed";
}

// An input the server's kernel held while the server did not read (its read allowance spent by a
// flood) is late through no fault of the network: its path starts at the kernel's receipt, so
// the wait shows in its `read` span instead of before the path begins.
TEST(FramePath, AnInputsPathStartsWhenTheKernelReceivedItNotWhenItWasRead) {
    auto c = testConfig();
    c.maxInputRate = 20;  // reads 8 x 20 messages a second once the first second's 160 are in
    TestServer srv(c);
    WsClient ws;
    ASSERT_EQ(ws.connect(srv.port(), "/api/v1/stream"), 101);
    ws.send(R"({"type": "resize", "seq": 1, "width": 32, "height": 18})");
    ASSERT_TRUE(ws.frameFor(1));
    constexpr std::uint64_t kFlood = 320;
    for (std::uint64_t seq = 2; seq <= kFlood; ++seq) sendCamera(ws, seq);
    auto f = ws.frameFor(kFlood, 10000ms);
    ASSERT_TRUE(f);
    ASSERT_EQ(f->header.inputSeq, kFlood);
    const auto readUs = f->header.pathUs[std::size_t(protocol::PathMark::Read)];
    ASSERT_NE(readUs, protocol::kNoPath);
    if (!kernelStampsTcp()) GTEST_SKIP() << "this kernel gives no receive timestamps on TCP";
    // About 160 messages waited behind the first second's: 160 / 160 a second.
    EXPECT_GE(readUs, 400'000u) << "the last input waited in the kernel until the server read it";
    EXPECT_LT(readUs, 5'000'000u);
}
