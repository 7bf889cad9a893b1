#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "server/LinkAdapter.h"

using namespace bodhi::server;

namespace {

/// A socket on a link of `capacity` bytes/s, written at `fps` as WsConnection does: before each
/// frame it samples the kernel queue, and a queue over the flight limit holds the frame back.
struct SimLink {
    double capacity = 0.0;
    double queue = 0.0;
    std::uint64_t written = 0;
    LinkMonitor monitor;
    RateAdapter adapter;
    int sent = 0, held = 0;
    double bytesSent = 0.0;
    double worstQueueMs = 0.0;
    LinkClock::time_point now{};

    /// Runs `seconds` of frames; `frameBytes` says how big the adapter's next frame is.
    void run(double seconds, double fps, double askedBps,
             const std::function<double(RateAdapter&)>& frameBytes, bool trackQueue = true) {
        const auto dt = std::chrono::duration_cast<LinkClock::duration>(
            std::chrono::duration<double>(1.0 / fps));
        bool pausing = false;
        for (int i = 0; i < int(seconds * fps); ++i) {
            now += dt;
            queue = std::max(0.0, queue - capacity / fps);
            monitor.sample(now, written, std::size_t(queue));
            const LinkReport links[] = {monitor.report()};
            adapter.update(now, links, askedBps);
            if (queue > double(monitor.flightLimit(std::size_t(1) << 20))) {
                if (!pausing) monitor.stalled();
                pausing = true;
                ++held;
                continue;
            }
            pausing = false;
            const double bytes = frameBytes(adapter);
            written += std::uint64_t(bytes);
            queue += bytes;
            bytesSent += bytes;
            ++sent;
            if (trackQueue) worstQueueMs = std::max(worstQueueMs, 1000.0 * queue / capacity);
        }
    }
    void resetCounts() {
        sent = held = 0;
        bytesSent = 0.0;
        worstQueueMs = 0.0;
    }
};

/// A video encoder that meets its target: each frame is the target's share of a second.
double videoFrame(const RateAdapter& a, double askedBps, double fps) {
    const double bps = a.targetBps() > 0.0 ? std::min(askedBps, a.targetBps()) : askedBps;
    return bps / 8.0 / fps;
}

/// A JPEG session whose frames are `full` bytes at quality 85 and scale 1 (bytes ~ quality,
/// ~ pixels): each frame is sized by the adapter and reported back to it, as the server does.
std::function<double(RateAdapter&)> jpegSession(double full, double fps) {
    return [=](RateAdapter& a) {
        const double s = a.scale();
        const double bytes = full * a.jpegQuality(85) / 85.0 * s * s;
        a.imageEncoded(std::size_t(bytes), fps, 85);
        return bytes;
    };
}

/// Writes `frames` frames of `bytes` every `periodMs` to a link of `capacity` bytes/s with no
/// delay (what the kernel holds is the link's queue), sampling before each as WsConnection does.
void saturate(LinkMonitor& m, LinkClock::time_point& t, std::uint64_t& written, double capacity,
              double bytes, int periodMs, int frames) {
    double queue = 0.0;
    for (int i = 0; i < frames; ++i) {
        t += std::chrono::milliseconds(periodMs);
        queue = std::max(0.0, queue - capacity * periodMs / 1000.0);
        m.sample(t, written, std::size_t(queue));
        written += std::uint64_t(bytes);
        queue += bytes;
    }
}

}  // namespace

TEST(LinkAdapter, AVideoStreamOnASlowLinkSettlesUnderItsCapacityAndKeepsItsFrameRate) {
    SimLink link;
    link.capacity = 4e6 / 8;  // 4 Mbit/s under an asked 12
    const double asked = 12e6, fps = 30;
    link.run(4, fps, asked, [&](RateAdapter& a) { return videoFrame(a, asked, fps); });
    link.resetCounts();
    link.run(6, fps, asked, [&](RateAdapter& a) { return videoFrame(a, asked, fps); });
    const double sentBps = link.bytesSent * 8.0 / 6.0;
    EXPECT_LE(sentBps, 4e6 * 1.02) << "more than the link carries, on average";
    EXPECT_GE(sentBps, 4e6 * 0.7) << "far under what the link carries";
    EXPECT_GE(link.sent, int(0.9 * 6 * fps)) << "held " << link.held;
    EXPECT_LE(link.worstQueueMs, 150.0);
}

TEST(LinkAdapter, AVideoStreamClimbsBackToItsAskedRateWhenTheLinkAllows) {
    SimLink link;
    link.capacity = 3e6 / 8;
    const double asked = 10e6, fps = 30;
    link.run(5, fps, asked, [&](RateAdapter& a) { return videoFrame(a, asked, fps); });
    ASSERT_LT(link.adapter.targetBps(), 3.5e6);
    link.capacity = 100e6 / 8;
    link.run(20, fps, asked, [&](RateAdapter& a) { return videoFrame(a, asked, fps); });
    EXPECT_DOUBLE_EQ(link.adapter.targetBps(), asked);
    EXPECT_FALSE(link.adapter.congested());
}

TEST(LinkAdapter, JpegFramesTooBigForTheLinkLoseQualityThenScaleAndKeepTheirRate) {
    SimLink link;
    link.capacity = 20e6 / 8;  // 20 Mbit/s; 400 KB frames at 30/s would need 96
    const double fps = 30, full = 400e3;
    const auto frame = jpegSession(full, fps);
    link.run(10, fps, 0.0, frame);
    link.resetCounts();
    link.run(5, fps, 0.0, frame);
    EXPECT_LT(link.adapter.jpegQuality(85), 85);
    EXPECT_LT(link.adapter.scale(), 1.0) << "quality alone cannot reach a quarter of the bytes";
    EXPECT_GE(link.sent, int(0.7 * 5 * fps)) << "held " << link.held;
    EXPECT_LE(link.worstQueueMs, 200.0);
}

TEST(LinkAdapter, AFastLinkChangesNothing) {
    SimLink link;
    link.capacity = 1e9 / 8;
    const double fps = 60, full = 400e3;
    link.run(5, fps, 0.0, jpegSession(full, fps));
    EXPECT_EQ(link.adapter.targetBps(), 0.0);
    EXPECT_EQ(link.adapter.jpegQuality(85), 85);
    EXPECT_EQ(link.adapter.scale(), 1.0);
    EXPECT_EQ(link.held, 0);
    EXPECT_EQ(link.monitor.report().stalls, 0u);
}

TEST(LinkAdapter, TheMonitorMeasuresTheCapacityOfABusyLinkOnly) {
    LinkMonitor m;
    LinkClock::time_point t{};
    std::uint64_t written = 0;
    const double capacity = 1e6;                        // bytes/s
    saturate(m, t, written, capacity, 100000, 50, 40);  // twice what the link drains
    EXPECT_NEAR(m.report().drainBytesPerS, capacity, 0.05 * capacity);
    EXPECT_GT(m.report().queueMs, 100.0);
    EXPECT_EQ(m.flightLimit(1 << 20), std::size_t(capacity * LinkMonitor::kTargetQueueMs / 1000));
    LinkMonitor idle;  // frames that always drain before the next: nothing to measure
    for (int i = 0; i < 40; ++i) idle.sample(t += std::chrono::milliseconds(33), 5000u * i, 0);
    EXPECT_EQ(idle.report().drainBytesPerS, 0.0);
    EXPECT_EQ(idle.flightLimit(1 << 20), std::size_t(1) << 20);
}

// A queue is no proof of a busy link: on a link with delay the last frames' bytes wait for their
// acknowledgement however idle it is, and what is acknowledged meanwhile is the session's own
// rate. Seconds of such samples at 30 frames a second must not replace the capacity the link
// showed when it was saturated; only once the window has passed with none higher does it fall.
TEST(LinkAdapter, ALinkWithDelayKeepsTheCapacityItShowedSaturated) {
    LinkMonitor m;
    LinkClock::time_point t{};
    std::uint64_t written = 0;
    const double capacity = 80000.0;                  // bytes/s
    saturate(m, t, written, capacity, 5000, 33, 30);  // 5 KB at 30 fps: 1.9x the capacity
    ASSERT_NEAR(m.report().drainBytesPerS, capacity, 0.1 * capacity);
    t += std::chrono::seconds(1);  // the queue drains
    m.sample(t, written, 0);
    // Then 1 KB frames (a quarter of the capacity) on a link whose acknowledgements come 100 ms
    // late: three frames always wait in the kernel.
    auto slowStream = [&](double seconds) {
        for (int i = 0; i < int(seconds * 30); ++i) {
            t += std::chrono::milliseconds(33);
            written += 1000;
            m.sample(t, written, 3000);
        }
    };
    slowStream(5.0);
    EXPECT_NEAR(m.report().drainBytesPerS, capacity, 0.1 * capacity);
    slowStream(11.0);
    EXPECT_LT(m.report().drainBytesPerS, 0.5 * capacity);
}

namespace {

/// A path with `minRttMs` of delay and a bottleneck of `capacity` bytes/s, as the kernel reports
/// it (TcpPath): a round trip's worth of bytes is always in flight, the bottleneck's queue grows
/// the round trip, the congestion window never fills (nothing unsent).
struct DelayPath {
    double capacity = 0.0, minRttMs = 0.0;
    double bottleneck = 0.0;  // bytes queued at the bottleneck
    std::uint64_t written = 0;
    LinkMonitor monitor;
    RateAdapter adapter;
    int congestedFrames = 0;
    LinkClock::time_point now{};

    void run(int frames, double fps, double askedBps) {
        for (int i = 0; i < frames; ++i) {
            now += std::chrono::microseconds(std::int64_t(1e6 / fps));
            bottleneck = std::max(0.0, bottleneck - capacity / fps);
            const double inFlight = bottleneck + capacity * minRttMs / 1000.0;
            const TcpPath path{minRttMs + 1000.0 * bottleneck / capacity, minRttMs, 0, {}};
            monitor.sample(now, written, std::size_t(std::min(inFlight, double(written))), path);
            const LinkReport links[] = {monitor.report()};
            adapter.update(now, links, askedBps);
            congestedFrames += adapter.congested();
            const double bytes = videoFrame(adapter, askedBps, fps);
            written += std::uint64_t(bytes);
            bottleneck += bytes;
        }
    }
};

}  // namespace

// Bytes in flight on a path with delay are no queue: a 10 Mbit/s stream on a 100 Mbit/s path
// with a 60 ms round trip keeps its rate (read as a queue, a round trip's worth of them was 60 ms
// of "delay" and the session was throttled towards nothing). The same delay in front of a
// bottleneck slower than the stream still reads as congestion, and the rate settles under it.
TEST(LinkAdapter, APathWithDelayIsCongestedOnlyWhenItsRoundTripGrows) {
    DelayPath fast;
    fast.capacity = 100e6 / 8;
    fast.minRttMs = 60.0;
    fast.run(300, 30.0, 10e6);
    EXPECT_EQ(fast.congestedFrames, 0);
    EXPECT_EQ(fast.adapter.targetBps(), 10e6);
    DelayPath slow;
    slow.capacity = 4e6 / 8;
    slow.minRttMs = 60.0;
    slow.run(300, 30.0, 10e6);
    EXPECT_GT(slow.congestedFrames, 0);
    EXPECT_NEAR(slow.monitor.report().drainBytesPerS, slow.capacity, 0.15 * slow.capacity);
    EXPECT_LT(slow.adapter.targetBps(), 4e6);
    EXPECT_GT(slow.adapter.targetBps(), 2e6);
}
