#pragma once
// Counters and histograms for GET /metrics, in the Prometheus text format by its naming rules
// (base units: seconds and bytes; counters end in _total). Written by hand rather than with
// prometheus-cpp: the exposition is ~150 lines here, and prometheus-cpp would bring its own
// registry, HTTP server and CMake packages for a page Beast already serves (README).
// Updated from any thread: plain atomics for counters, a mutex around the histograms.
#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "core/FrameDesc.h"
#include "core/FrameImage.h"
#include "protocol/Stream.h"

namespace bodhi::server {

/// Upper bounds (seconds) of every duration histogram: 0.1 ms to 30 s, ×2-2.5 apart, so both a
/// data-centre GPU's sub-millisecond passes and llvmpipe's seconds-long frames land inside.
inline constexpr std::array<double, 17> kDurationBuckets = {
    0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
    0.1,    0.25,    0.5,    1.0,   2.5,    5.0,   10.0, 30.0};

/// A cumulative histogram with kDurationBuckets (not thread-safe: Metrics locks around it).
struct Histogram {
    std::array<std::uint64_t, kDurationBuckets.size()> counts{};  ///< per bucket, not cumulative
    std::uint64_t count = 0;
    double sum = 0.0;
    void observe(double seconds);
};

/// The route label of an HTTP request: a fixed set, so a client cannot mint label values
/// (session ids become "{id}", every static file "static").
std::string_view routeLabel(std::string_view path);

class Metrics {
public:
    std::atomic<std::uint64_t> framesRendered{0};
    std::atomic<std::uint64_t> framesRefined{0};       ///< of framesRendered, still refinements
    std::atomic<std::uint64_t> refinementsDropped{0};  ///< of those, out of date: not sent
    std::atomic<std::uint64_t> renderErrors{0};
    std::atomic<std::uint64_t> rendersAbandoned{0};  ///< queued REST renders whose client left
    std::atomic<std::uint64_t> framesSent{0};        ///< WebSocket frames fully written
    std::atomic<std::uint64_t> framesDropped{0};     ///< replaced in a mailbox before being sent
    std::atomic<std::uint64_t> bytesSent{0};         ///< image bytes over REST and WebSocket
    std::atomic<std::uint64_t> httpRequests{0};
    std::atomic<std::uint64_t> httpErrors{0};
    std::atomic<std::uint64_t> cacheHits{0};
    std::atomic<std::uint64_t> notModified{0};
    std::atomic<std::uint64_t> wsMessagesIn{0};
    std::atomic<std::uint64_t> wsErrors{0};
    std::atomic<std::uint64_t> wsCoalesced{0};     ///< over --max-input-rate: replaced unapplied
    std::atomic<std::uint64_t> wsFlightPauses{0};  ///< frames held back by --max-bytes-in-flight
    std::atomic<std::uint64_t> wsReadPauses{0};    ///< reads held back: input allowance spent
    std::atomic<std::uint64_t> connectionsRefused{0};  ///< over a connection limit
    /// Video streams that changed to or from their economy settings (EncoderLoad).
    std::atomic<std::uint64_t> videoEconomySwitches{0};
    std::atomic<std::int64_t> videoEncodersBehind{0};  ///< 1 while the encode threads are behind
    std::atomic<std::int64_t> connections{0};          ///< open TCP connections, all kinds
    std::atomic<std::int64_t> httpInFlight{0};  ///< requests read whose answer is not written
    std::atomic<std::int64_t> wsConnections{0};
    std::atomic<std::int64_t> pendingFrames{0};  ///< frames in mailboxes or being written
    std::atomic<std::int64_t> pendingBytes{0};   ///< their bytes: bounded by 2 frames a socket

    void addFrame(const core::FrameImage& f);
    /// One WebSocket message of `format` written, `bytes` long (header included).
    void addSent(core::ImageFormat format, std::size_t bytes);
    /// One stage image encoded by `encoder` in `ms`, `bytes` long.
    void addEncode(core::Encoder encoder, double ms, std::size_t bytes);
    /// From a session's input applied to the first frame rendered with it, encoded.
    void addInputToFrame(double seconds);
    /// One input's way from its receipt in the kernel to its frame's last byte in the kernel: the
    /// span up to each protocol::PathMark from the one before (the first from the receipt), s.
    void addInputPath(const std::array<double, protocol::kPathMarks>& stageSeconds);
    /// One HTTP answer written: `route` from routeLabel(), `seconds` from request read to written.
    void addHttp(std::string_view route, std::string_view method, int status, double seconds);
    /// Encoder of the most recent stage encoded, and how many stages each encoder made.
    core::Encoder lastEncoder() const { return mLastEncoder.load(); }
    std::uint64_t encoded(core::Encoder e) const;
    std::string prometheus(std::size_t sessions) const;

private:
    mutable std::mutex mMutex;
    std::map<std::string, Histogram> mPassGpu;
    Histogram mReadback, mRenderCpu, mGpuTotal, mLatency, mInputToFrame, mInputToSocket;
    std::array<Histogram, protocol::kPathMarks> mInputStage{};
    std::array<Histogram, core::kEncoderNames.size()> mEncode{};
    std::array<std::uint64_t, core::kEncoderNames.size()> mEncoderBytes{};
    std::array<std::atomic<std::uint64_t>, core::kImageFormatNames.size()> mSentMessages{};
    std::array<std::atomic<std::uint64_t>, core::kImageFormatNames.size()> mSentBytes{};
    /// (route, method, status) -> duration histogram.
    std::map<std::tuple<std::string, std::string, int>, Histogram> mHttp;
    std::atomic<core::Encoder> mLastEncoder{core::Encoder::TurboJpeg};
};

}  // namespace bodhi::server
