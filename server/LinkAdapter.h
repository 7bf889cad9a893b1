#pragma once
// Link adaptation: what a socket's kernel queue says about its link, and what a session sends
// because of it. Pure logic (no sockets, no clock of its own), so the tests drive it with made-up
// links; the WebSocket connection feeds LinkMonitor, the render service asks RateAdapter.
//
// The measurement: right before a frame is written, the bytes the kernel still holds for the
// socket (SIOCOUTQ: unsent plus unacknowledged) are what the link has not drained of the frames
// before. Zero there means the link keeps up. Non-zero means it was busy the whole time since the
// previous frame was written, so the bytes it acknowledged meanwhile over that time are its
// capacity; so is the kernel's own delivery-rate sample (TCP_INFO) when the sender was not what
// limited it. The capacity is the largest such sample of the last kCapacityWindowMs (lost or
// delayed acknowledgements only ever make a sample smaller), and the queue over it is the delay
// a new frame would wait. A queue is no proof of a busy link: on a link with delay the last
// frame's bytes wait for their acknowledgement however idle it is, and the bytes acknowledged
// meanwhile are then the session's own rate, smaller than the capacity. So the maximum is kept
// per slot of time (not over the last few samples, which such a stream replaces within a
// fraction of a second), over a window as long as the adapter's cycle of holding below the
// capacity and probing past it, in which the link is saturated again and measured.
//
// Where the kernel says the path's round trip (TcpPath), the bytes in flight are not taken for a
// queue at all: a path with delay holds a round trip's worth of them however idle it is. The
// queue is then what the round trip has grown by over its smallest (the bottleneck's queue) plus
// what the socket holds unsent, in drain time; the link is busy, and its acknowledgements a
// capacity sample, only while one of the two is there.
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "server/TcpInfo.h"

namespace bodhi::server {

using LinkClock = std::chrono::steady_clock;

/// One socket's link as last measured.
struct LinkReport {
    double drainBytesPerS = 0.0;  ///< measured capacity (0: never saturated, so unknown)
    double queueMs = 0.0;         ///< what the kernel held at the last sample, in drain time
    std::uint64_t stalls = 0;     ///< frames held back because the kernel held too much
};

/// Per socket, on its strand.
class LinkMonitor {
public:
    /// `written`: every byte handed to the kernel so far; `queued`: what it still holds; `path`:
    /// its round trip, unsent bytes and delivery-rate sample, if it says them (TcpInfo.h).
    void sample(LinkClock::time_point now, std::uint64_t written, std::size_t queued,
                std::optional<TcpPath> path = std::nullopt);
    void stalled() { ++mReport.stalls; }
    const LinkReport& report() const { return mReport; }
    /// How much the kernel may hold before the next frame waits: ~kTargetQueueMs of the measured
    /// capacity (plus the path's smallest round trip of it: bytes in flight are no queue), but at
    /// least two frames of `frameBytes` (a link that carries frames one by one must not wait for
    /// each to drain before the next is written) and kMinFlightBytes, never above `configured`;
    /// `configured` while the link has not been measured.
    std::size_t flightLimit(std::size_t configured, std::size_t frameBytes = 0) const;

    static constexpr double kTargetQueueMs = 60.0;
    static constexpr std::size_t kMinFlightBytes = 32 * 1024;
    static constexpr double kCapacityWindowMs = 10000.0;
    static constexpr double kCapacitySlotMs = 500.0;
    /// A round trip this much over its smallest is a queue at the bottleneck, not jitter.
    static constexpr double kBusyRttGrowthMs = 5.0;

private:
    void addRate(LinkClock::time_point now, double rate);
    /// The largest rate sampled in each kCapacitySlotMs of the window (slot index = time / slot).
    struct RateSlot {
        std::int64_t slot = -1;
        double rate = 0.0;
    };
    std::array<RateSlot, std::size_t(kCapacityWindowMs / kCapacitySlotMs)> mRates{};
    LinkReport mReport;
    std::optional<LinkClock::time_point> mLastAt;
    double mMinRttMs = 0.0;  ///< the path's smallest round trip, when the kernel said it
    std::uint64_t mLastAcked = 0;
};

/// Per session: the bitrate (video) or JPEG quality and scale it sends at.
class RateAdapter {
public:
    /// Before each frame, the reports of its sockets. `askedBps`: the video bitrate asked for
    /// (0 for image sessions: no ceiling of their own).
    void update(LinkClock::time_point now, std::span<const LinkReport> links, double askedBps);
    /// The bit rate to send at: for video min(asked, what the link allows); for images 0 while
    /// the link keeps up (no limit), else what it allows.
    double targetBps() const { return mTargetBps; }
    bool congested() const { return mCongested; }

    /// Image sessions: a frame of `bytes` was encoded at jpegQuality() and scale(), for a stream
    /// of `fps` frames a second; moves quality, then scale, toward the target's bytes a frame.
    void imageEncoded(std::size_t bytes, double fps, int askedQuality);
    int jpegQuality(int asked) const { return mQuality > 0 && mQuality < asked ? mQuality : asked; }
    double scale() const { return mScale; }

    static constexpr double kCongestedQueueMs = 30.0;
    static constexpr int kMinJpegQuality = 30;
    static constexpr double kMinScale = 0.5;
    static constexpr int kFramesBeforeScaling = 15;
    /// Fewer pixels only for a link this much slower than the lowest quality's frames need: a
    /// link a little short of them (or a client that reads a little slowly) gets fewer JPEG bytes
    /// at the asked size, which costs the GPU nothing (a new size costs it its targets).
    static constexpr double kScaleAboveCapacity = 1.5;

private:
    double mTargetBps = 0.0;
    double mCapacityBps = 0.0;  ///< what the link carried when it was last congested
    bool mCongested = false;
    std::uint64_t mStallsSeen = 0;
    LinkClock::time_point mLastDecrease{};
    LinkClock::time_point mLastIncrease{};
    LinkClock::time_point mCalmSince{};
    int mQuality = 0;  ///< 0: as asked
    double mScale = 1.0;
    /// Frames in a row over budget at the lowest quality and far over the link's capacity.
    int mOverAtFloor = 0;
};

}  // namespace bodhi::server
