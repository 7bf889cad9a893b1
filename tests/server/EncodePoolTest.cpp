// EncodePool: jobs run on its threads, REST and session lanes take turns, post() after stop()
// refuses (returns false, runs nothing), a throwing job leaves its thread alive.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "server/EncodePool.h"

using namespace bodhi::server;
using namespace std::chrono_literals;

namespace {

// Blocks the pool's one thread until released, so the test controls what is queued meanwhile.
struct Gate {
    std::promise<void> entered, release;
    std::shared_future<void> go{release.get_future().share()};
    void post(EncodePool& pool) {
        ASSERT_TRUE(pool.post(EncodeLane::Rest, [this] {
            entered.set_value();
            go.wait();
        }));
        entered.get_future().wait();
    }
};

}  // namespace

TEST(EncodePool, RunsJobsOnItsOwnThreads) {
    EncodePool pool(2);
    std::promise<std::thread::id> ran;
    ASSERT_TRUE(pool.post(EncodeLane::Session, [&] { ran.set_value(std::this_thread::get_id()); }));
    auto f = ran.get_future();
    ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
    EXPECT_NE(f.get(), std::this_thread::get_id());
    EXPECT_EQ(pool.threads(), 2);
}

TEST(EncodePool, LanesTakeTurnsSoABurstOfRestDoesNotStarveSessions) {
    EncodePool pool(1);
    Gate gate;
    gate.post(pool);
    std::mutex m;
    std::vector<char> order;
    auto job = [&](char c) {
        return [&, c] {
            std::lock_guard lock(m);
            order.push_back(c);
        };
    };
    for (int i = 0; i < 6; ++i) ASSERT_TRUE(pool.post(EncodeLane::Rest, job('r')));
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(pool.post(EncodeLane::Session, job('s')));
    EXPECT_EQ(pool.queued(), 9u);
    gate.release.set_value();
    for (int i = 0; i < 500 && pool.queued() > 0; ++i) std::this_thread::sleep_for(2ms);
    pool.stop();  // finishes the running job
    std::lock_guard lock(m);
    // The gate was a REST job, so sessions go first, then the lanes alternate.
    EXPECT_EQ(std::string(order.begin(), order.end()), "srsrsrrrr");
}

TEST(EncodePool, PostAfterStopReturnsFalseAndNeverRunsTheJob) {
    EncodePool pool(2);
    pool.stop();
    auto owned = std::make_shared<int>(7);
    std::weak_ptr<int> watch = owned;
    bool ran = false;
    EXPECT_FALSE(pool.post(EncodeLane::Rest, [&ran, owned = std::move(owned)] { ran = true; }));
    EXPECT_FALSE(ran);
    EXPECT_TRUE(watch.expired());  // the refused job's captures are released at once
    pool.stop();                   // idempotent
}

TEST(EncodePool, StopDropsQueuedJobsButFinishesTheRunningOne) {
    EncodePool pool(1);
    Gate gate;
    gate.post(pool);
    std::atomic<int> ran{0};
    for (int i = 0; i < 4; ++i) ASSERT_TRUE(pool.post(EncodeLane::Session, [&] { ++ran; }));
    std::thread releaser([&] {
        std::this_thread::sleep_for(50ms);
        gate.release.set_value();
    });
    pool.stop();  // waits for the gate job, drops the four
    releaser.join();
    EXPECT_EQ(ran.load(), 0);
    EXPECT_EQ(pool.queued(), 0u);
}

TEST(EncodePool, AThrowingJobIsCountedAndTheThreadLives) {
    EncodePool pool(1);
    ASSERT_TRUE(pool.post(EncodeLane::Rest, [] { throw std::runtime_error("boom"); }));
    std::promise<void> after;
    ASSERT_TRUE(pool.post(EncodeLane::Rest, [&] { after.set_value(); }));
    EXPECT_EQ(after.get_future().wait_for(5s), std::future_status::ready);
    EXPECT_EQ(pool.jobsThrown(), 1u);
}

TEST(EncodePool, DefaultThreadsLeaveRoomForTheRenderAndNetworkThreads) {
    const int hw = static_cast<int>(std::thread::hardware_concurrency());
    EXPECT_EQ(defaultEncodeThreads(2), std::max(1, hw - 3));
    EXPECT_EQ(defaultEncodeThreads(1000), 1);
}
