#pragma once
// One session's H.264 stream: its encoder (opened at the frame's size, opened again when the size
// changes, and when the encode threads fall behind or catch up: VideoSettings::economyParams
// while they are behind, EncoderLoad), the order frames are coded in, and key-frame requests.
// Encode threads call it; the caller holds lock() around encode() and the delivery of what it
// returns, so every watcher gets the access units in coding order even when two encode threads
// finish close together.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "codec/Video.h"
#include "core/FrameImage.h"
#include "server/EncoderLoad.h"
#include "server/ServerConfig.h"

namespace bodhi::server {

/// The rate frames reach a stream's encoder at: a running mean of the intervals between them,
/// each counted as at most kIdleGapS (a pause in the user's input is not a slow stream).
class FrameRateMeter {
public:
    void frame(std::chrono::steady_clock::time_point at);
    /// Frames a second, at most `planned` (and `planned` until two frames were seen).
    double fps(double planned) const;

    static constexpr double kIdleGapS = 0.5;
    static constexpr double kWeight = 1.0 / 8.0;  ///< of each new interval in the mean

private:
    std::optional<std::chrono::steady_clock::time_point> mLast;
    double mMeanIntervalS = 0.0;
};

class VideoStream {
public:
    /// `load`: the encoders' load the stream follows (nullptr: always its full settings).
    explicit VideoStream(VideoSettings settings, EncoderLoad* load = nullptr)
        : mSettings(std::move(settings)), mLoad(load) {}

    struct Unit {
        std::vector<std::uint8_t> bytes;
        bool key = false;
        int bitrateKbps = 0;
        double encodeMs = 0.0;
        core::Encoder encoder = core::Encoder::X264;
        bool economy = false;   ///< coded with the economy settings
        bool switched = false;  ///< the first unit after the stream changed settings
    };

    std::mutex& lock() { return mMutex; }
    /// Codes the final stage of frame `frameId` (rendered `at`) at `bitrateKbps` for a stream
    /// planned at `fps`. The encoder's rate control is told the planned rate; where frames come
    /// slower (a renderer that cannot keep up, inputs that come slower), the bitrate it is given
    /// is scaled by planned / measured rate, so each frame may take the bytes the stream's
    /// bitrate affords it at the rate frames really come. nullopt: the frame is older than one
    /// already coded (an encode thread overtook it), so it is dropped, never coded out of order.
    /// Throws codec::CodecError. Caller holds lock().
    std::optional<Unit> encode(const core::StageImage& stage, std::uint64_t frameId, double fps,
                               int bitrateKbps,
                               std::chrono::steady_clock::time_point at =
                                   std::chrono::steady_clock::now());
    /// The next frame is an IDR (a new watcher, a client that lost its place). Any thread.
    void requestKey() { mKeyRequested = true; }
    /// Access units coded, and of them IDRs.
    std::uint64_t units() const { return mUnits.load(); }
    std::uint64_t keys() const { return mKeys.load(); }

private:
    /// Whether the next unit needs a new encoder, and with which settings (mEconomy set).
    bool needsEncoder(const core::StageImage& stage, std::chrono::steady_clock::time_point now,
                      bool& switched);

    VideoSettings mSettings;
    EncoderLoad* mLoad = nullptr;
    bool mEconomy = false;  ///< the encoder codes the economy settings (under lock())
    std::mutex mMutex;
    std::unique_ptr<codec::video::Encoder> mEncoder;
    std::uint64_t mLastFrameId = 0;
    FrameRateMeter mRate;
    std::vector<std::uint8_t> mNv12;  ///< the CPU conversion, when the renderer sent RGBA8
    /// The most the encoder's bitrate is scaled up by for a slow stream: a frame never takes
    /// more than this many planned frames' bytes, however rarely frames come.
    static constexpr double kMaxRateScale = 8.0;
    std::atomic<bool> mKeyRequested{false};
    std::atomic<std::uint64_t> mUnits{0}, mKeys{0};
};

}  // namespace bodhi::server
