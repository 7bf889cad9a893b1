#pragma once
// Counters for GET /metrics (Prometheus text format). Updated from any thread: plain atomics for
// counters, a mutex only around the per-pass timing map.
#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include "protocol/FrameImage.h"

namespace bodhi::server {

class Metrics {
public:
    std::atomic<std::uint64_t> framesRendered{0};
    std::atomic<std::uint64_t> renderErrors{0};
    std::atomic<std::uint64_t> framesSent{0};     ///< WebSocket frames fully written
    std::atomic<std::uint64_t> framesDropped{0};  ///< replaced in a mailbox before being sent
    std::atomic<std::uint64_t> bytesSent{0};      ///< image bytes over REST and WebSocket
    std::atomic<std::uint64_t> httpRequests{0};
    std::atomic<std::uint64_t> httpErrors{0};
    std::atomic<std::uint64_t> cacheHits{0};
    std::atomic<std::uint64_t> notModified{0};
    std::atomic<std::uint64_t> wsMessagesIn{0};
    std::atomic<std::uint64_t> wsErrors{0};
    std::atomic<std::uint64_t> wsCoalesced{0};     ///< over --max-input-rate: replaced unapplied
    std::atomic<std::uint64_t> wsFlightPauses{0};  ///< frames held back by --max-bytes-in-flight
    std::atomic<std::uint64_t> connectionsRefused{0};  ///< over a connection limit
    std::atomic<std::int64_t> connections{0};          ///< open TCP connections, all kinds
    std::atomic<std::int64_t> httpInFlight{0};  ///< requests read whose answer is not written
    std::atomic<std::int64_t> wsConnections{0};
    std::atomic<std::int64_t> pendingFrames{0};  ///< frames in mailboxes or being written
    std::atomic<std::int64_t> pendingBytes{0};   ///< their bytes: bounded by 2 frames a socket

    void addFrame(const protocol::FrameImage& f);
    /// One stage image encoded by `encoder` in `ms`, `bytes` long.
    void addEncode(protocol::Encoder encoder, double ms, std::size_t bytes);
    /// Encoder of the most recent stage encoded, and how many stages each encoder made.
    protocol::Encoder lastEncoder() const { return mLastEncoder.load(); }
    std::uint64_t encoded(protocol::Encoder e) const;
    std::string prometheus(std::size_t sessions) const;

private:
    struct Sum {
        double total = 0.0;
        std::uint64_t count = 0;
    };
    mutable std::mutex mMutex;
    std::map<std::string, Sum> mPassGpuMs;
    Sum mReadbackMs, mRenderCpuMs, mEncodeMs, mGpuTotalMs, mLatencyMs;
    std::array<Sum, protocol::kEncoderNames.size()> mEncoderMs{};
    std::array<std::uint64_t, protocol::kEncoderNames.size()> mEncoderBytes{};
    std::atomic<protocol::Encoder> mLastEncoder{protocol::Encoder::TurboJpeg};
};

}  // namespace bodhi::server
