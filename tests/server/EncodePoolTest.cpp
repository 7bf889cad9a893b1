// EncodePool: jobs run on its threads, as many at once as it has threads; REST and session lanes
// take turns; post() after stop() refuses (returns false, runs nothing); a throwing job leaves its
// thread alive.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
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

namespace {

// Jobs that each hold until released: how many run at once is what the pool really runs in
// parallel, observed, not its thread count.
int concurrentJobs(EncodePool& pool, int jobs) {
    std::mutex m;
    std::condition_variable cv;
    int running = 0, peak = 0, done = 0;
    bool release = false;
    for (int i = 0; i < jobs; ++i)
        EXPECT_TRUE(pool.post(i % 2 ? EncodeLane::Rest : EncodeLane::Session, [&] {
            std::unique_lock lock(m);
            peak = std::max(peak, ++running);
            cv.notify_all();
            cv.wait(lock, [&] { return release; });
            --running;
            ++done;
            cv.notify_all();
        }));
    std::unique_lock lock(m);
    // Wait until no more jobs start: each start is given 200 ms to follow the last one.
    int seen = -1;
    while (seen != running) {
        seen = running;
        cv.wait_for(lock, 200ms, [&] { return running != seen; });
    }
    const int atOnce = peak;
    release = true;
    cv.notify_all();
    EXPECT_TRUE(cv.wait_for(lock, 5s, [&] { return done == jobs; }));
    return atOnce;
}

}  // namespace

TEST(EncodePool, APoolOfNThreadsRunsNJobsAtOnceAndQueuesTheRest) {
    for (int n : {1, 3}) {
        EncodePool pool(n);
        EXPECT_EQ(concurrentJobs(pool, 2 * n + 1), n) << n << " threads";
    }
}

// The default leaves one hardware thread to the render thread and one to each network thread,
// and takes every other one; past the machine's size it still encodes on one thread.
TEST(EncodePool, DefaultThreadsFillTheHardwareLeftByTheRenderAndNetworkThreads) {
    const int hw = static_cast<int>(std::thread::hardware_concurrency());
    for (int io = 0; io <= hw + 1; ++io) {
        const int n = defaultEncodeThreads(io);
        EXPECT_GE(n, 1) << io;
        if (n > 1) {
            EXPECT_EQ(1 + io + n, hw) << io << " network threads";
        } else {
            EXPECT_GE(1 + io + 1, hw) << io << " network threads: a thread left idle";
        }
    }
    EncodePool pool(defaultEncodeThreads(0));
    EXPECT_EQ(concurrentJobs(pool, hw + 1), std::max(1, hw - 1));
}
