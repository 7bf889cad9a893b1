// FrameCache: the LRU of encoded REST frames. Hits return the stored frame and refresh it, the
// least recently used goes first, both bounds (entries, bytes) hold after every put, a frame over
// the byte bound or a cache of 0 entries stores nothing, and a replaced key is counted once.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "server/FrameCache.h"

using namespace bodhi::server;

namespace {

std::shared_ptr<const CachedFrame> frame(std::size_t bytes, char fill = 'x') {
    auto f = std::make_shared<CachedFrame>();
    f->contentType = "image/jpeg";
    f->body.assign(bytes, fill);
    f->headers = {{"X-Bodhi-Frame-Id", std::string(1, fill)}};
    return f;
}

}  // namespace

TEST(FrameCache, AMissIsNullAndAHitIsTheStoredFrame) {
    FrameCache cache(4, 1024);
    EXPECT_EQ(cache.find(1), nullptr);
    auto f = frame(10, 'a');
    cache.put(1, f);
    EXPECT_EQ(cache.find(1), f);  // the same object: a hit copies no bytes
    EXPECT_EQ(cache.find(2), nullptr);
    EXPECT_EQ(cache.size(), 1u);
}

TEST(FrameCache, TheLeastRecentlyUsedEntryIsEvictedFirstAndAHitRefreshesIt) {
    FrameCache cache(2, 1024);
    cache.put(1, frame(10));
    cache.put(2, frame(10));
    ASSERT_NE(cache.find(1), nullptr);  // 1 is now newer than 2
    cache.put(3, frame(10));
    EXPECT_EQ(cache.size(), 2u);
    EXPECT_NE(cache.find(1), nullptr);
    EXPECT_EQ(cache.find(2), nullptr) << "2 was the least recently used";
    EXPECT_NE(cache.find(3), nullptr);
}

TEST(FrameCache, TheByteBoundEvictsOldFramesUntilTheNewOneFits) {
    FrameCache cache(100, 100);
    cache.put(1, frame(40));
    cache.put(2, frame(40));
    cache.put(3, frame(40));  // 120 bytes: 1 must go
    EXPECT_EQ(cache.find(1), nullptr);
    EXPECT_NE(cache.find(2), nullptr);
    EXPECT_NE(cache.find(3), nullptr);
    cache.put(4, frame(90));  // only 4 fits
    EXPECT_EQ(cache.size(), 1u);
    EXPECT_NE(cache.find(4), nullptr);
}

TEST(FrameCache, AFrameOverTheByteBoundIsNotStoredAndEvictsNothing) {
    FrameCache cache(4, 100);
    cache.put(1, frame(50));
    cache.put(2, frame(101));
    EXPECT_EQ(cache.find(2), nullptr);
    EXPECT_NE(cache.find(1), nullptr);
    EXPECT_EQ(cache.size(), 1u);
}

TEST(FrameCache, ZeroEntriesTurnsTheCacheOff) {
    FrameCache cache(0, 1 << 20);
    cache.put(1, frame(10));
    EXPECT_EQ(cache.find(1), nullptr);
    EXPECT_EQ(cache.size(), 0u);
}

TEST(FrameCache, ReplacingAKeyCountsItsBytesOnce) {
    FrameCache cache(4, 100);
    cache.put(1, frame(60, 'a'));
    cache.put(1, frame(60, 'b'));  // if the old 60 bytes were still counted, 1 would evict itself
    auto hit = cache.find(1);
    ASSERT_NE(hit, nullptr);
    EXPECT_EQ(hit->body[0], 'b');
    cache.put(2, frame(40));  // 60 + 40 = 100 fits exactly
    EXPECT_NE(cache.find(1), nullptr);
    EXPECT_NE(cache.find(2), nullptr);
    EXPECT_EQ(cache.size(), 2u);
}

TEST(FrameCache, AnEvictedFrameStaysValidForAReaderThatHoldsIt) {
    FrameCache cache(1, 1024);
    cache.put(1, frame(10, 'a'));
    auto held = cache.find(1);  // a response still being written
    cache.put(2, frame(10, 'b'));
    EXPECT_EQ(cache.find(1), nullptr);
    ASSERT_NE(held, nullptr);
    EXPECT_EQ(held->body, std::string(10, 'a'));
}

// Several REST handlers hit the cache at once; under ASan (tools/fuzz.sh tests) a frame freed
// while still listed, or a list and index out of step, shows up here.
TEST(FrameCache, ConcurrentPutsAndFindsReturnTheRightFramesWithinTheEntryBound) {
    constexpr std::size_t kEntries = 8;
    FrameCache cache(kEntries, 1 << 20);
    std::atomic<bool> wrongFrame{false}, overBound{false};
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&, t] {
            for (int i = 0; i < 2000; ++i) {
                const std::uint64_t key = static_cast<std::uint64_t>((i * 7 + t) % 32);
                if (auto hit = cache.find(key)) {
                    if (hit->body.size() != 16 + key % 48) wrongFrame = true;
                } else {
                    cache.put(key, frame(16 + key % 48));
                }
                if (cache.size() > kEntries) overBound = true;
            }
        });
    for (auto& th : threads) th.join();
    EXPECT_FALSE(wrongFrame.load());
    EXPECT_FALSE(overBound.load());
    EXPECT_LE(cache.size(), kEntries);
}
