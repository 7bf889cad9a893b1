// EncoderLoad: when the encode threads count as behind (every thread busy all the time), when
// as caught up (under 0.8 of them), no change within its dwell of the last, and
// streams switching one at a time; VideoStream: a stream re-opens with the economy settings at
// an IDR while the encoders are behind and with its own once they catch up, and one decoder
// follows it across both switches.
#include <gtest/gtest.h>

#include <chrono>

#include "codec/Video.h"
#include "server/EncoderLoad.h"
#include "server/VideoStream.h"
#include "tests/codec/H264Bits.h"

using namespace std::chrono_literals;
using bodhi::server::EncoderLoad;

namespace {
const EncoderLoad::Clock::time_point t0{};

/// Samples `jobs` running or waiting for 10 threads every 10 ms from `from` for `for_`; the
/// time after.
EncoderLoad::Clock::time_point hold(EncoderLoad& l, std::size_t jobs,
                                    EncoderLoad::Clock::time_point from,
                                    EncoderLoad::Clock::duration for_) {
    auto t = from;
    for (; t < from + for_; t += 10ms) l.sample(jobs, 10, t);
    return t;
}
}  // namespace

TEST(EncoderLoad, BehindOnlyWhileEveryThreadIsBusyAndNoFlapping) {
    EncoderLoad l;
    auto t = hold(l, 9, t0, 3s);  // 9 of 10 threads busy: not behind
    EXPECT_FALSE(l.behind());
    EXPECT_NEAR(l.meanJobsPerThread(), 0.9, 0.01);
    t = hold(l, 14, t, 30ms);  // a moment with jobs waiting is not a backlog
    EXPECT_FALSE(l.behind());
    t = hold(l, 11, t, 1s);  // every thread busy, one waiting, for a second
    EXPECT_TRUE(l.behind());
    const auto behindAt = t;
    t = hold(l, 2, t, 1s);  // drained, but within the dwell of the change
    EXPECT_TRUE(l.behind());
    EXPECT_LT(l.meanJobsPerThread(), EncoderLoad::kCaughtUpAt);
    t = hold(l, 2, t, 1500ms);
    EXPECT_FALSE(l.behind()) << "caught up once the dwell since " << (t - behindAt).count();
    EXPECT_EQ(l.changes(), 2u);
    // Between the two thresholds the state stays as it is.
    t = hold(l, 11, t, 3s);
    ASSERT_TRUE(l.behind());
    t = hold(l, 9, t, 4s);  // 0.9 a thread: above kCaughtUpAt
    EXPECT_TRUE(l.behind());
    hold(l, 7, t, 4s);
    EXPECT_FALSE(l.behind());
}

TEST(EncoderLoad, StreamsSwitchOneAtATime) {
    EncoderLoad l;
    EXPECT_TRUE(l.claimSwitch(t0));
    EXPECT_FALSE(l.claimSwitch(t0 + 50ms));
    EXPECT_TRUE(l.claimSwitch(t0 + 100ms));
}

TEST(EncoderLoad, AStreamCodesCavlcAtAnIdrWhileTheEncodersAreBehindAndCabacAfter) {
    EncoderLoad l;
    bodhi::server::VideoSettings v{"superfast", 1, 20, false, ""};
    ASSERT_EQ(v.economyParams, "cabac=0:8x8dct=0");
    bodhi::server::VideoStream stream(v, &l);
    bodhi::core::StageImage img;
    img.width = 160;
    img.height = 96;
    img.rgba8.assign(std::size_t(img.width) * img.height * 4, 90);
    std::uint64_t id = 0;
    auto t = t0;
    // One decoder for the whole stream, as a client keeps it: the switches are in-band.
    bodhi::codec::video::Decoder dec;
    auto next = [&] {
        for (auto& b : img.rgba8) b = std::uint8_t(b + 7);
        t += 33ms;
        auto u = stream.encode(img, ++id, 30.0, 800, t);
        EXPECT_TRUE(u);
        EXPECT_TRUE(dec.decode(u->bytes).has_value()) << "unit " << id;
        return *u;
    };
    auto u = next();
    EXPECT_TRUE(u.key);
    EXPECT_EQ(bodhi::test::ppsCabac(u.bytes), std::optional<bool>(true));
    EXPECT_FALSE(u.economy);
    EXPECT_FALSE(next().key) << "no new encoder while the load is as it was";

    t = hold(l, 11, t, 2s);
    ASSERT_TRUE(l.behind());
    u = next();
    EXPECT_TRUE(u.key && u.switched && u.economy) << "re-opened at an IDR";
    EXPECT_EQ(bodhi::test::ppsCabac(u.bytes), std::optional<bool>(false)) << "CAVLC";
    u = next();
    EXPECT_TRUE(!u.key && u.economy) << "and stays so";

    t = hold(l, 0, t, 3s);
    ASSERT_FALSE(l.behind());
    u = next();
    EXPECT_TRUE(u.key && u.switched && !u.economy);
    EXPECT_EQ(bodhi::test::ppsCabac(u.bytes), std::optional<bool>(true)) << "CABAC again";
    EXPECT_EQ(stream.keys(), 3u);
}
