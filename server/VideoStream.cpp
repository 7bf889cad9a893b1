#include "server/VideoStream.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "codec/ImageCodec.h"
#include "codec/Yuv.h"

namespace bodhi::server {

void FrameRateMeter::frame(std::chrono::steady_clock::time_point at) {
    if (mLast) {
        const double gap = std::clamp(std::chrono::duration<double>(at - *mLast).count(), 0.0,
                                      kIdleGapS);
        mMeanIntervalS = mMeanIntervalS > 0.0 ? mMeanIntervalS + kWeight * (gap - mMeanIntervalS)
                                              : gap;
    }
    mLast = at;
}

double FrameRateMeter::fps(double planned) const {
    if (mMeanIntervalS <= 0.0) return planned;
    return std::min(planned, 1.0 / mMeanIntervalS);
}

bool VideoStream::needsEncoder(const core::StageImage& stage,
                               std::chrono::steady_clock::time_point now, bool& switched) {
    // A hardware encoder codes at no CPU cost: it never economises.
    const bool want = mLoad && !mSettings.economyParams.empty() && mLoad->behind() &&
                      !(mEncoder && mEncoder->hardware());
    if (!mEncoder || mEncoder->width() != stage.width || mEncoder->height() != stage.height) {
        switched = mEncoder && want != mEconomy;
        mEconomy = want;  // a new encoder anyway: it takes the settings of the moment
        return true;
    }
    if (want == mEconomy || !mLoad->claimSwitch(now)) return false;
    mEconomy = want;
    switched = true;
    return true;
}

std::optional<VideoStream::Unit> VideoStream::encode(const core::StageImage& stage,
                                                     std::uint64_t frameId, double fps,
                                                     int bitrateKbps,
                                                     std::chrono::steady_clock::time_point at) {
    if (frameId <= mLastFrameId) return std::nullopt;
    mLastFrameId = frameId;
    const auto t0 = std::chrono::steady_clock::now();
    mRate.frame(at);
    const double scale = std::min(fps / mRate.fps(fps), kMaxRateScale);
    const int codedKbps = int(std::lround(bitrateKbps * scale));
    bool key = mKeyRequested.exchange(false);
    bool switched = false;
    if (needsEncoder(stage, at, switched)) {
        codec::video::EncoderConfig cfg;
        cfg.width = stage.width;
        cfg.height = stage.height;
        cfg.fps = fps;
        cfg.bitrateKbps = codedKbps;
        cfg.preset = mSettings.preset;
        cfg.x264Params = mEconomy ? x264ParamsBehind(mSettings) : mSettings.x264Params;
        cfg.threads = mSettings.threads;
        cfg.crf = mSettings.crf;
        cfg.allowHardware = mSettings.allowHardware;
        mEncoder.reset();  // one session at a time: NVENC limits how many a GPU opens
        mEncoder = std::make_unique<codec::video::Encoder>(cfg);
        key = true;
    }
    mEncoder->setBitrateKbps(codedKbps);
    const auto layout = codec::yuv::Nv12Layout::of(stage.width, stage.height);
    std::span<const std::uint8_t> nv12 = stage.nv12Pixels();
    if (nv12.size() < layout.bytes()) {
        const auto rgba = stage.pixels();
        if (rgba.size() < std::size_t(stage.width) * stage.height * 4)
            throw codec::CodecError("the final stage has no pixels to code");
        mNv12.resize(layout.bytes());
        codec::yuv::rgbaToNv12(rgba, layout, mNv12);
        nv12 = mNv12;
    }
    auto au = mEncoder->encode(nv12, key);
    if (au.bytes.empty()) throw codec::CodecError(mEncoder->name() + " gave no access unit");
    Unit u;
    u.bytes = std::move(au.bytes);
    u.key = au.key;
    u.bitrateKbps = bitrateKbps;
    u.encoder = mEncoder->hardware() ? core::Encoder::Nvenc : core::Encoder::X264;
    u.economy = mEconomy && !mEncoder->hardware();
    u.switched = switched;
    u.encodeMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ++mUnits;
    if (u.key) ++mKeys;
    return u;
}

}  // namespace bodhi::server
