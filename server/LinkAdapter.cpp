#include "server/LinkAdapter.h"

#include <algorithm>
#include <cmath>

namespace bodhi::server {
namespace {

double ms(LinkClock::duration d) {
    return std::chrono::duration<double, std::milli>(d).count();
}

/// A decrease aims this far under what the link drained, so the queue it built empties.
constexpr double kDecrease = 0.85;
/// Without congestion the rate rises this much every kIncreaseEveryMs, once kCalmMs have passed.
constexpr double kIncrease = 1.08;
constexpr double kIncreaseEveryMs = 250.0;
constexpr double kCalmMs = 1000.0;
/// At most one decrease per this long: the queue needs a moment to show the last one.
constexpr double kDecreaseEveryMs = 300.0;
/// For this long after congestion the rate rises no higher than kBelowCapacity of what the link
/// then carried; only later does it probe beyond (the link may have grown).
constexpr double kHoldMs = 5000.0;
constexpr double kBelowCapacity = 0.95;

}  // namespace

void LinkMonitor::addRate(LinkClock::time_point now, double rate) {
    const auto slot = std::int64_t(ms(now.time_since_epoch()) / kCapacitySlotMs);
    RateSlot& s = mRates[std::size_t(slot) % mRates.size()];
    if (s.slot != slot) s = {slot, 0.0};
    s.rate = std::max(s.rate, rate);
    double best = 0.0;
    for (const auto& r : mRates)
        if (r.slot > slot - std::int64_t(mRates.size())) best = std::max(best, r.rate);
    mReport.drainBytesPerS = best;
}

void LinkMonitor::sample(LinkClock::time_point now, std::uint64_t written, std::size_t queued,
                         std::optional<TcpPath> path) {
    const std::uint64_t acked = written >= queued ? written - queued : 0;
    const double rttGrowthMs = path ? std::max(0.0, path->srttMs - path->minRttMs) : 0.0;
    if (path) mMinRttMs = path->minRttMs;
    const bool busy = path ? path->notSentBytes > 0 || rttGrowthMs >= kBusyRttGrowthMs : queued > 0;
    if (mLastAt && queued > 0 && busy) {
        // Busy (a queue at the bottleneck or bytes unsent; where the kernel says no round trip,
        // any byte it still holds): what left the queue meanwhile is what the link carries.
        const double dt = ms(now - *mLastAt) / 1000.0;
        if (dt >= 0.02 && acked > mLastAcked) addRate(now, double(acked - mLastAcked) / dt);
        // The kernel's sample counts only while there is a queue: on an idle link it is the
        // application's rate, whatever its flag says.
        if (path && path->deliveryRate && *path->deliveryRate > 0.0)
            addRate(now, *path->deliveryRate);
    }
    if (!mLastAt || ms(now - *mLastAt) >= 20.0 || queued == 0) {
        mLastAt = now;
        mLastAcked = acked;
    }
    // The delay a new frame would wait: the bottleneck's queue, plus what the socket holds
    // unsent (without the kernel's path, everything it holds) at the capacity.
    mReport.queueMs = 0.0;
    if (queued == 0) return;
    const double waiting =
        path ? double(std::min<std::uint64_t>(path->notSentBytes, queued)) : double(queued);
    if (mReport.drainBytesPerS > 0.0) mReport.queueMs = 1000.0 * waiting / mReport.drainBytesPerS;
    mReport.queueMs += rttGrowthMs;
}

std::size_t LinkMonitor::flightLimit(std::size_t configured, std::size_t frameBytes) const {
    if (mReport.drainBytesPerS <= 0.0) return configured;
    const auto byRate = std::size_t(mReport.drainBytesPerS * (kTargetQueueMs + mMinRttMs) / 1000.0);
    return std::min(configured, std::max({kMinFlightBytes, byRate, 2 * frameBytes}));
}

void RateAdapter::update(LinkClock::time_point now, std::span<const LinkReport> links,
                         double askedBps) {
    double drain = 0.0, queue = 0.0;
    std::uint64_t stalls = 0;
    for (const auto& l : links) {
        if (l.drainBytesPerS > 0.0)
            drain = drain > 0.0 ? std::min(drain, l.drainBytesPerS) : l.drainBytesPerS;
        queue = std::max(queue, l.queueMs);
        stalls += l.stalls;
    }
    const bool newStalls = stalls > mStallsSeen;
    mStallsSeen = stalls;
    mCongested = queue > kCongestedQueueMs || newStalls;
    if (askedBps > 0.0 && mTargetBps <= 0.0) mTargetBps = askedBps;
    if (mCongested) {
        mCalmSince = now;
        if (drain > 0.0 && ms(now - mLastDecrease) >= kDecreaseEveryMs) {
            mCapacityBps = drain * 8.0;
            const double allowed = mCapacityBps * kDecrease;
            mTargetBps = mTargetBps > 0.0 ? std::min(mTargetBps * kDecrease, allowed) : allowed;
            mLastDecrease = now;
        }
        return;
    }
    if (mTargetBps <= 0.0 || ms(now - mCalmSince) < kCalmMs ||
        ms(now - mLastIncrease) < kIncreaseEveryMs)
        return;
    mLastIncrease = now;
    double ceiling = askedBps > 0.0 ? askedBps : mTargetBps * kIncrease;
    if (mCapacityBps > 0.0 && ms(now - mCalmSince) < kHoldMs)
        ceiling = std::min(ceiling, mCapacityBps * kBelowCapacity);
    if (mTargetBps >= ceiling) return;
    mTargetBps = std::min(mTargetBps * kIncrease, ceiling);
    if (askedBps > 0.0) {
        mTargetBps = std::min(mTargetBps, askedBps);
    } else if (mQuality == 0 && mScale >= 1.0) {
        mTargetBps = 0.0;  // images back at what was asked: no limit until the link says so
    }
}

void RateAdapter::imageEncoded(std::size_t bytes, double fps, int askedQuality) {
    if (mTargetBps <= 0.0 && mQuality == 0 && mScale >= 1.0) return;
    const double budget = mTargetBps > 0.0 ? mTargetBps / 8.0 / std::max(fps, 1.0) : 0.0;
    int q = mQuality > 0 ? mQuality : askedQuality;
    if (budget > 0.0 && double(bytes) > budget * 1.1) {
        // JPEG bytes fall roughly in proportion to quality between 30 and 90: step by the excess.
        if (q > kMinJpegQuality) {
            const double over = double(bytes) / budget;
            q = std::max(kMinJpegQuality, int(std::lround(q / std::min(over, 1.6))));
        } else if (mCapacityBps > 0.0 &&
                   double(bytes) * 8.0 * std::max(fps, 1.0) > kScaleAboveCapacity * mCapacityBps &&
                   ++mOverAtFloor >= kFramesBeforeScaling) {
            mScale = std::max(kMinScale, mScale * 0.88);
            mOverAtFloor = 0;
        }
    } else if (budget <= 0.0 || double(bytes) < budget * 0.6) {
        mOverAtFloor = 0;
        if (mScale < 1.0)
            mScale = std::min(1.0, mScale / 0.88);
        else
            q = std::min(askedQuality, q + 4);
    }
    mQuality = q >= askedQuality ? 0 : q;
}

}  // namespace bodhi::server
