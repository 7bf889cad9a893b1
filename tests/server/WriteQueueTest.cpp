// What a WebSocket has yet to write, without a socket: latest wins for pictures, video units in
// order until the client falls behind, the key frame a socket waits for, the bounded texts; and
// the header marks and path spans a socket adds to a shared frame.
#include <gtest/gtest.h>

#include "server/FrameStamp.h"
#include "server/WriteQueue.h"

using namespace bodhi::server;
using namespace std::chrono_literals;
using bodhi::protocol::PathMark;

namespace {

const auto t0 = std::chrono::steady_clock::time_point{} + 1h;

WriteQueue::Frame picture(std::uint64_t id) {
    auto f = std::make_shared<EncodedFrame>();
    f->frameId = id;
    f->bytes = 100 * id;
    return f;
}

WriteQueue::Frame unit(std::uint64_t id, bool key) {
    auto f = std::make_shared<EncodedFrame>();
    f->frameId = id;
    f->video = true;
    f->key = key;
    return f;
}

std::uint32_t u32At(const FrameHeaderBytes& h, std::size_t offset) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v |= std::uint32_t(h[offset + i]) << (8 * i);
    return v;
}

}  // namespace

TEST(WriteQueue, ANewPictureReplacesTheUnsentOneAndAnOlderOneIsRefused) {
    WriteQueue q;
    EXPECT_TRUE(q.offer(picture(1), t0).queued);
    const auto o = q.offer(picture(3), t0 + 1ms);
    EXPECT_TRUE(o.queued);
    ASSERT_EQ(o.dropped.size(), 1u);
    EXPECT_EQ(o.dropped[0]->frameId, 1u);
    // Encoders finish out of order: frame 2 after 3 is never shown.
    const auto late = q.offer(picture(2), t0 + 2ms);
    EXPECT_FALSE(late.queued);
    EXPECT_TRUE(late.dropped.empty());
    const auto taken = q.take();
    EXPECT_EQ(taken.frame->frameId, 3u);
    EXPECT_EQ(taken.queuedAt, t0 + 1ms);
    EXPECT_TRUE(q.empty());
}

TEST(WriteQueue, VideoWaitsForAKeyFrameAsksForItOnceThenQueuesUnitsInOrder) {
    WriteQueue q;
    const auto first = q.offer(unit(1, false), t0);
    EXPECT_FALSE(first.queued);
    EXPECT_TRUE(first.askKey);
    EXPECT_FALSE(q.offer(unit(2, false), t0).askKey);  // asked already
    EXPECT_EQ(q.videoSkipped(), 2u);
    EXPECT_TRUE(q.offer(unit(3, true), t0).queued);
    for (std::uint64_t id = 4; id < 4 + WriteQueue::kMaxVideo - 1; ++id) {
        const auto o = q.offer(unit(id, false), t0);
        EXPECT_TRUE(o.queued) << id;
        EXPECT_TRUE(o.dropped.empty()) << id;
    }
    std::vector<std::uint64_t> order;
    while (!q.empty()) order.push_back(q.take().frame->frameId);
    EXPECT_EQ(order, (std::vector<std::uint64_t>{3, 4, 5, 6}));
}

TEST(WriteQueue, AClientThatDoesNotReadLosesItsUnitsAndWaitsForTheNextKeyFrame) {
    WriteQueue q;
    q.offer(unit(1, true), t0);
    for (std::uint64_t id = 2; id <= WriteQueue::kMaxVideo; ++id) q.offer(unit(id, false), t0);
    const auto over = q.offer(unit(WriteQueue::kMaxVideo + 1, false), t0);
    EXPECT_FALSE(over.queued);
    EXPECT_TRUE(over.askKey);
    EXPECT_EQ(over.dropped.size(), WriteQueue::kMaxVideo);
    EXPECT_TRUE(q.empty());
    EXPECT_FALSE(q.offer(unit(10, false), t0).queued);  // undecodable without its key frame
    const auto key = q.offer(unit(11, true), t0);
    EXPECT_TRUE(key.queued);
    EXPECT_TRUE(q.offer(unit(12, false), t0).queued);
}

TEST(WriteQueue, TextsAreBoundedAndClearEmptiesBoth) {
    WriteQueue q;
    for (std::size_t i = 0; i < WriteQueue::kMaxTexts; ++i) EXPECT_TRUE(q.pushText("t"));
    EXPECT_FALSE(q.pushText("over"));
    EXPECT_EQ(q.popText(), "t");
    q.offer(picture(1), t0);
    EXPECT_EQ(q.clear().size(), 1u);
    EXPECT_TRUE(q.empty());
    EXPECT_FALSE(q.popText().has_value());
}

TEST(FrameStamp, TheHeaderGetsTheMarksInMicrosecondsAfterTheArrivalAndThePreviousWrite) {
    InputPath p;
    p.arrived = t0;
    p[PathMark::Read] = t0 + 500us;
    p[PathMark::Applied] = t0 + 1ms;
    p[PathMark::Submitted] = t0 + 2ms;
    p[PathMark::GpuDone] = t0 + 10ms;
    p[PathMark::Encoded] = t0 + 12ms;
    const SocketMarks marks{t0 + 13ms, t0 + 15ms};
    FrameHeaderBytes h{};
    h.fill(0xee);
    stampHeader(h, p, marks, 4321);
    const std::uint32_t want[] = {500, 1000, 2000, 10000, 12000, 13000, 15000};
    for (std::size_t i = 0; i < bodhi::protocol::kHeaderPathMarks; ++i)
        EXPECT_EQ(u32At(h, bodhi::protocol::kPathOffset + 4 * i), want[i]) << i;
    EXPECT_EQ(u32At(h, bodhi::protocol::kPrevWriteOffset), 4321u);
    EXPECT_EQ(h[0], 0xee);  // the shared header's own fields are left alone

    // No input path: the encoded marks stay, only the previous write is this socket's.
    FrameHeaderBytes none{};
    none.fill(0xff);
    stampHeader(none, std::nullopt, marks, 7);
    EXPECT_EQ(u32At(none, bodhi::protocol::kPathOffset), bodhi::protocol::kNoPath);
    EXPECT_EQ(u32At(none, bodhi::protocol::kPrevWriteOffset), 7u);
}

TEST(FrameStamp, PathSpansRunMarkToMarkAndAnEarlierMarkCountsZero) {
    InputPath p;
    p.arrived = t0;
    p[PathMark::Read] = t0 + 1ms;
    p[PathMark::Applied] = t0 + 1ms;
    p[PathMark::Submitted] = t0 + 3ms;
    p[PathMark::GpuDone] = t0 + 2ms;  // before Submitted: 0, and the next span starts at 3 ms
    p[PathMark::Encoded] = t0 + 6ms;
    const auto s = pathSpans(p, SocketMarks{t0 + 7ms, t0 + 9ms}, t0 + 13ms);
    const double want[] = {0.001, 0.0, 0.002, 0.0, 0.003, 0.001, 0.002, 0.004};
    for (std::size_t i = 0; i < bodhi::protocol::kPathMarks; ++i)
        EXPECT_NEAR(s[i], want[i], 1e-9) << i;
}
