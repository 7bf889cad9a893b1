// The REST render queue and the memory-trim rule, each alone.
#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/JobQueue.h"
#include "server/MemoryTrim.h"

namespace bodhi::server {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

RenderJob job(int width, double predictedMs, Clock::time_point queuedAt,
              std::function<bool()> gone = {}) {
    RenderJob j;
    j.desc.width = width;
    j.predictedMs = predictedMs;
    j.queuedAt = queuedAt;
    j.clientGone = std::move(gone);
    return j;
}

TEST(JobQueue, TakesTheCheapestFirst) {
    const auto t = Clock::now();
    JobQueue q;
    q.push(job(1, 300.0, t));
    q.push(job(2, 10.0, t));
    q.push(job(3, 100.0, t));
    std::vector<int> order;
    while (auto j = q.takeNext(t)) order.push_back(j->desc.width);
    EXPECT_EQ(order, (std::vector<int>{2, 3, 1}));
    EXPECT_TRUE(q.empty());
    EXPECT_FALSE(q.takeNext(t).has_value());
}

TEST(JobQueue, AnExpensiveJobThatWaitedItsCostGoesBeforeANewCheapOne) {
    const auto t = Clock::now();
    JobQueue q;
    q.push(job(1, 200.0, t));                     // waited 250 ms by `now`: key -50
    q.push(job(2, 10.0, t + milliseconds(250)));  // just arrived: key 10
    const auto next = q.takeNext(t + milliseconds(250));
    ASSERT_TRUE(next.has_value());
    EXPECT_EQ(next->desc.width, 1);
}

TEST(JobQueue, JobsWhoseClientLeftAreTakenApartAndAnswered) {
    const auto t = Clock::now();
    JobQueue q;
    q.push(job(1, 1.0, t, [] { return true; }));
    q.push(job(2, 1.0, t, [] { return false; }));
    q.push(job(3, 1.0, t));
    auto gone = q.takeGone();
    ASSERT_EQ(gone.size(), 1u);
    EXPECT_EQ(gone[0].desc.width, 1);
    EXPECT_EQ(q.size(), 2u);
    int answered = 0;
    gone[0].done = [&](RenderResult r) {
        ++answered;
        EXPECT_TRUE(r.error);
        throw std::runtime_error("a completion that throws");  // must not escape
    };
    EXPECT_NO_THROW(answerAll(gone, std::make_exception_ptr(std::runtime_error("gone"))));
    EXPECT_EQ(answered, 1);
    EXPECT_EQ(q.takeAll().size(), 2u);
    EXPECT_TRUE(q.empty());
}

TEST(MemoryTrim, SmallFramesNeverTrim) {
    MemoryTrim trim;
    const auto t = Clock::now();
    auto wake = t + std::chrono::hours(1);
    trim.frameRendered(MemoryTrim::kTrimPixels / 2, t);
    EXPECT_FALSE(trim.due(t + std::chrono::seconds(10), wake));
    EXPECT_EQ(wake, t + std::chrono::hours(1));
}

TEST(MemoryTrim, ALargeFrameTrimsAfterThreeQuarterSizeFramesOnce) {
    MemoryTrim trim;
    const auto t = Clock::now();
    auto wake = t + std::chrono::hours(1);
    trim.frameRendered(4 * MemoryTrim::kTrimPixels, t);
    for (int i = 0; i < MemoryTrim::kTrimAfterFrames; ++i) {
        EXPECT_FALSE(trim.due(t, wake)) << i;
        trim.frameRendered(MemoryTrim::kTrimPixels, t);  // a quarter
    }
    EXPECT_TRUE(trim.due(t, wake));
    EXPECT_FALSE(trim.due(t, wake));  // counted afresh
}

TEST(MemoryTrim, ALargeFrameTrimsAfterTheIdleTimeAndSaysWhen) {
    MemoryTrim trim;
    const auto t = Clock::now();
    auto wake = t + std::chrono::hours(1);
    trim.frameRendered(MemoryTrim::kTrimPixels, t);
    EXPECT_FALSE(trim.due(t + milliseconds(100), wake));
    EXPECT_EQ(wake, t + MemoryTrim::kTrimIdle);
    EXPECT_TRUE(trim.due(t + MemoryTrim::kTrimIdle, wake));
}

TEST(MemoryTrim, PixelsCountEveryStageSupersampled) {
    core::FrameDesc d;
    d.width = 10;
    d.height = 10;
    d.quality.supersample = 2;
    d.stages = {core::Stage::Final, core::Stage::Depth};
    EXPECT_DOUBLE_EQ(MemoryTrim::pixelsOf(d), 10.0 * 10 * 4 * 2);
}

}  // namespace
}  // namespace bodhi::server
