#pragma once
// A FrameRenderer for server tests: no GPU, deterministic pixels that depend on the whole desc
// (so a camera change changes the image), optional noise (large JPEGs) and a simulated cost.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <tuple>

#include <time.h>

#include "codec/ImageCodec.h"
#include "core/FrameRenderer.h"
#include "protocol/Json.h"

namespace bodhi::test {

struct FakeRendererProbe {
    std::atomic<int> created{0};
    std::atomic<int> renders{0};
    std::atomic<int> timedPasses{0};  ///< renders whose desc asked for every pass timed
    std::mutex mutex;
    std::set<std::thread::id> threads;  ///< every thread that created or rendered
    core::FrameDesc lastDesc;       ///< what the last render() was given
    std::set<int> timedWidths;          ///< widths of the renders that timed every pass
    void note() {
        std::lock_guard lock(mutex);
        threads.insert(std::this_thread::get_id());
    }
    core::FrameDesc last() {
        std::lock_guard lock(mutex);
        return lastDesc;
    }
};

class FakeRenderer : public core::FrameRenderer {
public:
    struct Options {
        int sleepMs = 0;
        /// Busy work until the render thread has used this much CPU time, as a CPU renderer
        /// (llvmpipe) does: its wall time grows with whatever else runs on the cores.
        double spinCpuMs = 0.0;
        /// A render that costs this many ms per megapixel rendered (slept), reported as one
        /// timed "gbuffer" pass, so the server's cost model has a device to learn.
        double msPerMegapixel = 0.0;
        bool noise = false;  ///< incompressible pixels: big JPEGs for back-pressure tests
        /// Offers a "GPU" JPEG encoder: once setGpuJpeg(true), JPEG frames' final stage comes as
        /// StageImage::jpeg (TurboJPEG here) with no RGBA8, as the real renderer's does.
        bool gpuJpeg = false;
        /// With gpuJpeg on and > 0: the "GPU" JPEG of a final stage is a ready-made one of
        /// about this many KB (a noise band on a smooth picture, encoded once per size and then
        /// reused), so a test streams frames the size of the GPU renderer's real ones without
        /// paying TurboJPEG for each (the picture is the same every frame).
        int jpegKb = 0;
        /// Like the GL renderer: submit() renders but keeps the frame "in flight" (up to 3),
        /// and a later poll() completes it, so the server's submit/poll path is exercised.
        bool async = false;
        std::shared_ptr<FakeRendererProbe> probe;
        /// Fault injection: a desc with this exposure fails, as a lost GL context would: render()
        /// throws (failThrows) or reports FrameImage::error.
        float failExposure = -1.0f;
        bool failThrows = true;
    };
    explicit FakeRenderer(Options o) : mO(std::move(o)) {
        if (mO.probe) {
            ++mO.probe->created;
            mO.probe->note();
        }
    }

    core::FrameImage render(const core::FrameDesc& d) override {
        if (mO.probe) {
            {
                std::lock_guard lock(mO.probe->mutex);
                mO.probe->lastDesc = d;
                if (d.timePasses) mO.probe->timedWidths.insert(d.width);
            }
            ++mO.probe->renders;
            mO.probe->timedPasses += d.timePasses;
            mO.probe->note();
        }
        const auto t0 = std::chrono::steady_clock::now();
        if (d.exposure == mO.failExposure) {
            if (mO.failThrows) throw std::runtime_error("forced GL error: context lost");
            core::FrameImage failed;
            failed.error = "forced GL error: GL_OUT_OF_MEMORY";
            return failed;
        }
        if (mO.sleepMs > 0) std::this_thread::sleep_for(std::chrono::milliseconds(mO.sleepMs));
        if (mO.spinCpuMs > 0.0) spinCpu(mO.spinCpuMs);
        core::FrameImage img;
        if (mO.msPerMegapixel > 0.0) {
            const double ss = std::max(d.quality.supersample, 1);
            const double ms = mO.msPerMegapixel * d.width * d.height * ss * ss / 1e6;
            std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(ms));
            img.passes.push_back({"gbuffer", ms});
            img.gpuTotalMs = ms;
        }
        const std::uint64_t h = protocol::frameDescHash(d);
        for (auto stage : d.stages) {
            core::StageImage s;
            s.stage = stage;
            s.width = d.width;
            s.height = d.height;
            const std::size_t n = std::size_t(d.width) * d.height;
            const bool sized = mGpuJpegOn && mO.jpegKb > 0 && stage == core::Stage::Final &&
                               d.format == core::ImageFormat::Jpeg;
            s.rgba8.resize(sized ? 0 : n * 4);
            std::uint64_t rng = h ^ (static_cast<std::uint64_t>(stage) * 0x9e3779b97f4a7c15ull);
            // Base colour from the desc hash and the stage: smooth, so JPEG keeps it.
            const auto base = static_cast<std::uint8_t>((h >> (8 * static_cast<int>(stage) % 56)));
            for (int y = 0; y < (sized ? 0 : d.height); ++y)
                for (int x = 0; x < d.width; ++x) {
                    std::uint8_t* p = &s.rgba8[(std::size_t(y) * d.width + x) * 4];
                    if (mO.noise) {
                        rng = rng * 6364136223846793005ull + 1442695040888963407ull;
                        p[0] = static_cast<std::uint8_t>(rng >> 56);
                        p[1] = static_cast<std::uint8_t>(rng >> 48);
                        p[2] = static_cast<std::uint8_t>(rng >> 40);
                    } else {
                        p[0] = base;
                        p[1] = static_cast<std::uint8_t>(x * 255 / d.width);
                        p[2] = static_cast<std::uint8_t>(40 * static_cast<int>(stage));
                    }
                    p[3] = 255;
                }
            if (mGpuJpegOn && mO.jpegKb > 0 && stage == core::Stage::Final &&
                d.format == core::ImageFormat::Jpeg) {
                s.jpeg = sizedJpeg(d.width, d.height, d.jpegQuality);
                s.rgba8.clear();
            } else if (mGpuJpegOn && stage == core::Stage::Final &&
                       d.format == core::ImageFormat::Jpeg) {
                s.jpeg = codec::encodeJpeg(s.rgba8, s.width, s.height, d.jpegQuality, d.jpegChroma);
                s.rgba8.clear();
            }
            if (d.format == core::ImageFormat::Exr) {
                s.rgba32f.resize(n * 4);
                for (std::size_t i = 0; i < s.rgba32f.size(); ++i)
                    s.rgba32f[i] = s.rgba8[i] / 255.0f * 4.0f;  // HDR: beyond 1
            }
            img.stages.push_back(std::move(s));
            if (mO.msPerMegapixel > 0.0) continue;  // its one pass is above
            img.passes.push_back(
                {std::string(core::stageName(stage)), 0.1 * (static_cast<int>(stage) + 1)});
            img.gpuTotalMs += 0.1 * (static_cast<int>(stage) + 1);
        }
        img.readbackMs = 0.05;
        img.cpuMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                        .count();
        return img;
    }

    static double threadCpuMs() {
        timespec t{};
        ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
        return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
    }
    static void spinCpu(double ms) {
        const double end = threadCpuMs() + ms;
        volatile std::uint64_t x = 1;
        while (threadCpuMs() < end)
            for (int i = 0; i < 1000; ++i) x = x * 6364136223846793005ull + 1;
    }

    void submit(const core::FrameDesc& d, FrameDone done) override {
        if (!mO.async) return done(render(d));
        if (mPending.size() >= kInFlight) poll(0.0);  // the ring is full: the oldest completes
        mPending.push_back({render(d), std::move(done)});
    }
    std::size_t poll(double) override {
        std::size_t n = 0;
        while (!mPending.empty()) {
            auto p = std::move(mPending.front());
            mPending.pop_front();
            p.second(std::move(p.first));
            ++n;
        }
        return n;
    }
    std::size_t framesInFlight() const override { return mPending.size(); }
    std::size_t maxFramesInFlight() const override { return mO.async ? kInFlight : 1; }

    bool setGpuJpeg(bool on) override {
        mGpuJpegOn = on && mO.gpuJpeg;
        return mGpuJpegOn;
    }

    core::RendererInfo info() const override {
        core::RendererInfo i;
        i.glRenderer = "fake";
        i.glVendor = "bodhi tests";
        i.glVersion = "none";
        i.device = "no device";
        i.scenes = {"default", "sponza"};
        i.skies = {"default", "sunset"};
        i.gpuJpeg = mO.gpuJpeg;
        return i;
    }

private:
    /// A JPEG of w x h of about mO.jpegKb KB: smooth rows with a band of noise rows, the band's
    /// height found from the sizes of an all-smooth and an all-noise encode (bytes grow about
    /// linearly with the noisy rows). Cached per size and quality.
    std::vector<std::uint8_t> sizedJpeg(int w, int h, int quality) {
        const auto key = std::make_tuple(w, h, quality);
        if (auto it = mSized.find(key); it != mSized.end()) return it->second;
        auto picture = [&](int noiseRows) {
            std::vector<std::uint8_t> px(std::size_t(w) * h * 4);
            std::uint64_t rng = 0x2545f4914f6cdd1dull;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    std::uint8_t* p = &px[(std::size_t(y) * w + x) * 4];
                    rng = rng * 6364136223846793005ull + 1442695040888963407ull;
                    const bool noisy = y < noiseRows;
                    p[0] = noisy ? std::uint8_t(rng >> 56) : std::uint8_t(x * 255 / w);
                    p[1] = noisy ? std::uint8_t(rng >> 48) : std::uint8_t(y * 255 / h);
                    p[2] = noisy ? std::uint8_t(rng >> 40) : 96;
                    p[3] = 255;
                }
            return codec::encodeJpeg(px, w, h, quality);
        };
        const double target = mO.jpegKb * 1000.0;
        const double smooth = double(picture(0).size()), noisy = double(picture(h).size());
        const int rows =
            noisy <= smooth
                ? h
                : std::clamp(int(std::lround(h * (target - smooth) / (noisy - smooth))), 0, h);
        return mSized[key] = picture(rows);
    }

    static constexpr std::size_t kInFlight = 3;
    std::map<std::tuple<int, int, int>, std::vector<std::uint8_t>> mSized;
    Options mO;
    bool mGpuJpegOn = false;
    std::deque<std::pair<core::FrameImage, FrameDone>> mPending;
};

}  // namespace bodhi::test
