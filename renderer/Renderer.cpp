#include "renderer/Renderer.h"

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <functional>
#include <future>
#include <system_error>
#include <thread>

#include "core/Paths.h"
#include "core/Validate.h"
#include "renderer/Pipeline.h"
#include "renderer/SkyGpu.h"
#include "renderer/StageReadback.h"
#include "renderer/gl/EglContext.h"
#include "renderer/jpeg/JpegEncoder.h"
#include "renderer/passes/TemporalPass.h"
#include "renderer/scene/Environment.h"
#include "renderer/scene/SceneLibrary.h"
#include "renderer/video/Nv12Pass.h"

#ifndef BODHI_ASSET_DIR
#define BODHI_ASSET_DIR ""
#endif

namespace bodhi::render {
namespace fs = std::filesystem;
using core::Stage;

std::string resolveAssetDir(const std::string& fromOptions, std::string_view dataDir) {
    if (!fromOptions.empty()) return fromOptions;
    if (const char* env = std::getenv("BODHI_ASSETS"); env && *env) return env;
    return core::dataPath(dataDir, "assets", BODHI_ASSET_DIR);
}

namespace {

// Defence in depth: every entry point validates, and so does the renderer, through the same
// core::validate (core/Knobs.h holds the ranges), without throwing on the frame path.
std::string sanityError(const core::FrameDesc& d) {
    try {
        core::validate(d);
    } catch (const core::ValidationError& e) {
        return e.field + ": " + e.what();
    }
    return {};
}

}  // namespace

struct Renderer::Impl {
    static constexpr std::size_t kGpuJpeg = ~std::size_t(0);  ///< Slot::offsets: GPU-encoded
    static constexpr std::size_t kNv12 = kGpuJpeg - 1;        ///< Slot::offsets: in Slot::nv12
    static constexpr bool isRgba(std::size_t offset) { return offset < kNv12; }
    /// Blocking waits (render(), a full ring) give up on a fence after this and look again.
    static constexpr double kWaitMs = 10'000.0;
    /// Above this many bytes of stages to copy out, complete() copies them in parallel.
    static constexpr std::size_t kParallelCopyBytes = std::size_t(16) << 20;
    /// One frame in flight: its readback buffers stay untouched until its fence signals, and
    /// while `lent` is set (its pixels lent to a FrameImage: cleared, on whichever thread, when
    /// the frame's last holder lets go).
    struct Slot {
        gl::Fence fence;
        gl::ReadbackBuffer pixels;  ///< RGBA8 of every stage read back, back to back
        gl::ReadbackBuffer jpeg;    ///< the GPU encoder's output
        gl::ReadbackBuffer nv12;    ///< the final stage of an H.264 frame, as NV12
        std::size_t nv12Bytes = 0;
        std::vector<gl::GpuTimer::Span> spans;
        std::vector<std::size_t> offsets;  ///< per stage: where in `pixels`, or kGpuJpeg
        int jpegQuality = 0;
        core::JpegChroma jpegChroma = core::JpegChroma::Sub420;
        core::FrameImage image;
        FrameDone done;
        std::chrono::steady_clock::time_point submitted;
        bool busy = false;
        std::shared_ptr<std::atomic<bool>> lent = std::make_shared<std::atomic<bool>>(false);

        bool free() const { return !busy && !lent->load(std::memory_order_acquire); }
    };

    RendererOptions options;
    std::string assetDir;
    gl::EglContext context;
    std::unique_ptr<Pipeline> pipeline;
    // Parsed on the library's worker; uploaded here (the render thread) on first use and kept
    // within options.sceneCacheBytes, least recently drawn evicted first ("default" stays).
    std::shared_ptr<scene::SceneLibrary> library;
    struct Uploaded {
        std::unique_ptr<SceneGpu> gpu;
        std::uint64_t bytes = 0, lastUse = 0;
        std::uint64_t generation = 0;  ///< the library's, when uploaded: a changed file differs
    };
    std::map<std::string, Uploaded> scenes;
    std::uint64_t useClock = 0;
    std::map<std::string, SkyGpu> skies;
    gl::Program skyPrefilter;  // sky_prefilter.comp, compiled with the first sky
    std::map<std::string, std::string> skyPaths;
    gl::GpuTimer timer;
    gl::Framebuffer readFbo{};
    std::uint64_t frames = 0;
    core::RendererInfo info;
    bool gpuJpegOn = false;
    bool lendPixels = false;
    /// kFramesInFlight at first; more are added while frames hold lent ones (at most
    /// kMaxLentFrames more: complete() lends no more than that).
    std::vector<std::unique_ptr<Slot>> slots;
    std::deque<Slot*> inFlight;  ///< oldest first
    /// Temporal histories by FrameDesc::historyId, and the one a frame without an id uses
    /// (reset every frame: such a frame is the first of a history).
    std::map<std::uint64_t, TemporalHistory> histories;
    TemporalHistory stillHistory;

    /// The history a temporal frame uses (null: not temporal); drops idle ones and, past
    /// kMaxHistories, the least recently used.
    TemporalHistory* historyFor(const core::FrameDesc& desc);

    void submit(const core::FrameDesc& desc, FrameDone done);
    std::size_t poll(double waitMs);
    void complete(Slot& slot);
    void readRaw(Stage s, const FrameSetup& setup, core::StageImage& img);

    ~Impl() {
        // Finish what is in flight (its callbacks still run), before the context goes, and let
        // the holders of lent pixels (encodes on other threads) finish reading them.
        while (!inFlight.empty()) poll(kWaitMs);
        const auto giveUp = std::chrono::steady_clock::now() + std::chrono::seconds(30);
        while (lentFrames() > 0 && std::chrono::steady_clock::now() < giveUp)
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        if (lentFrames() > 0)
            std::fprintf(stderr, "bodhi: renderer closing with %zu frames' pixels still lent\n",
                         lentFrames());
    }

    std::size_t lentFrames() const {
        std::size_t n = 0;
        for (const auto& s : slots) n += s->lent->load(std::memory_order_acquire);
        return n;
    }
    std::size_t lentBytes() const {
        std::size_t n = 0;
        for (const auto& s : slots)
            if (s->lent->load(std::memory_order_acquire)) n += s->pixels.size() + s->nv12.size();
        return n;
    }
    /// Lends the slot's stages read back to its frame instead of copying them: false when
    /// lending is off, nothing was read back, an EXR frame needs them as floats too, or the
    /// limits on lent frames and bytes are reached.
    bool lend(Slot& slot);

    explicit Impl(const RendererOptions& o)
        : options(o),
          assetDir(resolveAssetDir(o.assetDir, core::dataDir(o.dataDir))),
          context(o.gpuIndex),
          library(std::make_shared<scene::SceneLibrary>(o.sceneLimits, o.sceneCacheBytes)) {
        for (std::size_t i = 0; i < kFramesInFlight; ++i) slots.push_back(std::make_unique<Slot>());
        const gl::ContextInfo ctx = gl::contextInfo();
        info.glRenderer = ctx.renderer;
        info.glVendor = ctx.vendor;
        info.glVersion = ctx.version;
        info.device = context.describe();
        if (o.log) {
            std::fprintf(
                stderr,
                "bodhi: GL_RENDERER %s\nbodhi: GL_VENDOR %s\nbodhi: GL_VERSION %s\nbodhi: %s\n",
                info.glRenderer.c_str(), info.glVendor.c_str(), info.glVersion.c_str(),
                info.device.c_str());
            gl::installDebugLog();
        }
        library->add("default", o.scenePath.empty() ? assetDir + "/default.glb" : o.scenePath);
        if (!o.scenesDir.empty()) {
            std::vector<std::string> skipped;
            library->watch(o.scenesDir, &skipped);
            for (const auto& s : skipped)
                std::fprintf(stderr, "bodhi: not served: %s\n", s.c_str());
        }
        info.sceneLimits = o.sceneLimits;
        std::weak_ptr<scene::SceneLibrary> weak = library;
        info.sceneList = [weak] {
            auto lib = weak.lock();
            return lib ? lib->list() : std::vector<core::SceneEntry>{};
        };
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(assetDir + "/skies", ec))
            if (e.path().extension() == ".exr")
                skyPaths[e.path().stem().string()] = e.path().string();
        if (skyPaths.count(o.defaultSky))
            skyPaths["default"] = skyPaths[o.defaultSky];
        else if (!skyPaths.empty())
            skyPaths["default"] = skyPaths.begin()->second;
        for (const auto& e : library->list()) info.scenes.push_back(e.name);
        for (const auto& [name, path] : skyPaths) info.skies.push_back(name);
        pipeline = std::make_unique<Pipeline>(o.gpuJpeg);
        // A missing encoder row leaves its work to the CPU: a driver without it is still a
        // renderer (the server encodes JPEG and converts to NV12 itself).
        info.gpuJpeg = pipeline->available(PassId::Jpeg);
        if (info.gpuJpeg)
            info.gpuJpegNote = "GL compute JPEG encoder ready";
        else if (!o.gpuJpeg)
            info.gpuJpegNote = "GPU JPEG encoder disabled";
        else
            info.gpuJpegNote =
                "GPU JPEG encoder unavailable: " + pipeline->unavailableReason(PassId::Jpeg);
        if (o.log && o.gpuJpeg && !info.gpuJpeg)
            std::fprintf(stderr, "bodhi: %s\n", info.gpuJpegNote.c_str());
        if (o.log && !pipeline->available(PassId::Nv12))
            std::fprintf(stderr, "bodhi: GPU NV12 pass unavailable: %s\n",
                         pipeline->unavailableReason(PassId::Nv12).c_str());
        info.rasterAuto = pipeline->rasterAtomic64() ? "compute" : "hardware";
        if (o.log)
            std::fprintf(stderr, "bodhi: raster=auto is %s here (%s)\n", info.rasterAuto.c_str(),
                         pipeline->rasterAtomic64()
                             ? "64-bit atomics: one compute pass"
                             : "no 64-bit atomics: compute would take two passes");
        // Load the default scene and sky now: a broken asset is a start-up error, not a frame
        // error.
        scene("default");
        sky("default");
    }

    bool useComputeRaster(core::Raster r) const {
        return r == core::Raster::Compute ||
               (r == core::Raster::Auto && pipeline->rasterAtomic64());
    }

    SceneGpu& scene(const std::string& name) {
        const std::uint64_t generation = library->generation(name);
        auto it = scenes.find(name);
        if (it != scenes.end() && it->second.generation == generation) {
            it->second.lastUse = ++useClock;
            return *it->second.gpu;
        }
        // Its file changed (or it is gone): the library parses it again.
        if (it != scenes.end()) scenes.erase(it);
        // Waits only if the worker has not finished parsing it yet.
        auto cpu = library->get(name);
        Uploaded up;
        up.generation = generation;
        up.gpu = std::make_unique<SceneGpu>(*cpu, options.maxAnisotropy);
        up.bytes = scene::sceneBytes(*cpu);
        up.lastUse = ++useClock;
        library->release(name);  // the GPU holds it now
        if (options.log)
            std::fprintf(stderr, "bodhi: scene '%s' from %s: %zu triangles\n", name.c_str(),
                         cpu->sourcePath.c_str(), up.gpu->triangles());
        auto& slot = scenes[name] = std::move(up);
        evictScenes(name);
        return *slot.gpu;
    }

    void evictScenes(const std::string& keep) {
        for (;;) {
            std::uint64_t held = 0;
            auto oldest = scenes.end();
            for (auto i = scenes.begin(); i != scenes.end(); ++i) {
                held += i->second.bytes;
                if (i->first != keep && i->first != "default" &&
                    (oldest == scenes.end() || i->second.lastUse < oldest->second.lastUse))
                    oldest = i;
            }
            if (held <= options.sceneCacheBytes || oldest == scenes.end()) return;
            scenes.erase(oldest);
        }
    }

    SkyGpu& sky(const std::string& name) {
        auto it = skies.find(name);
        if (it != skies.end()) return it->second;
        auto p = skyPaths.find(name);
        if (p == skyPaths.end()) {
            if (skyPaths.empty() && name == "default") {
                // No sky installed: a uniform grey environment keeps the renderer usable.
                return skies[name] =
                           uploadSky(scene::constantLatLong(glm::vec3(0.5f)), prefilterProgram());
            }
            throw scene::SceneError("unknown sky '" + name + "'");
        }
        auto env = scene::loadLatLongExr(p->second);
        if (options.log && env.clampedTexels)
            std::fprintf(stderr,
                         "bodhi: sky '%s': %d texels clamped (negative, non-finite or > fp16)\n",
                         name.c_str(), env.clampedTexels);
        return skies[name] = uploadSky(env, prefilterProgram());
    }

    gl::Program& prefilterProgram() {
        if (!skyPrefilter) skyPrefilter = gl::Program::compute("sky_prefilter.comp");
        return skyPrefilter;
    }
};

Renderer::Renderer(const RendererOptions& options) : mImpl(std::make_unique<Impl>(options)) {
    if (!options.warmUp) return;
    core::FrameDesc d;
    d.width = 64;
    d.height = 36;
    const auto t0 = std::chrono::steady_clock::now();
    const core::FrameImage f = render(d);
    if (options.log)
        std::fprintf(
            stderr, "bodhi: warm-up frame %s in %.0f ms\n", f.ok() ? "rendered" : f.error.c_str(),
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
}
Renderer::~Renderer() = default;

core::RendererInfo Renderer::info() const {
    return mImpl->info;
}

void Renderer::registerScene(const std::string& name, const std::string& path) {
    mImpl->scenes.erase(name);
    mImpl->library->add(name, path);
    mImpl->info.scenes.clear();
    for (const auto& e : mImpl->library->list()) mImpl->info.scenes.push_back(e.name);
}

void Renderer::registerSky(const std::string& name, const std::string& path) {
    mImpl->skies.erase(name);
    mImpl->skyPaths[name] = path;
    mImpl->info.skies.clear();
    for (const auto& [n, p] : mImpl->skyPaths) mImpl->info.skies.push_back(n);
}

core::Camera Renderer::framingCamera(const std::string& scene) {
    return render::framingCamera(mImpl->scene(scene).focusBounds());
}

void Renderer::setShadowCache(bool on) {
    mImpl->pipeline->setReuse(PassId::ShadowMoments, on);
}

namespace {

double msBetween(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

void Renderer::Impl::readRaw(Stage s, const FrameSetup& setup, core::StageImage& img) {
    if (s == Stage::Final) {
        // Filled from the 8-bit view once it is back (complete()).
        const gl::Texture& raw = pipeline->stageBuffer(s);
        img.rgba32f.assign(std::size_t(raw.width()) * raw.height() * 4, 0.0f);
        img.rawWidth = raw.width();
        img.rawHeight = raw.height();
        return;
    }
    readRawStage(pipeline->stageBuffer(s), s, setup.camera.nearPlane, setup.camera.farPlane, img,
                 int(setup.uniforms.supersample));
}

TemporalHistory* Renderer::Impl::historyFor(const core::FrameDesc& desc) {
    const auto now = std::chrono::steady_clock::now();
    const auto idle = std::chrono::duration<double>(kHistoryIdleSeconds);
    for (auto it = histories.begin(); it != histories.end();)
        it = now - it->second.lastUse > idle ? histories.erase(it) : std::next(it);
    if (desc.quality.temporal != core::Temporal::Taa) return nullptr;
    if (desc.historyId == 0) return &stillHistory;
    if (!histories.count(desc.historyId) && histories.size() >= kMaxHistories) {
        auto oldest = histories.begin();
        for (auto it = histories.begin(); it != histories.end(); ++it)
            if (it->second.lastUse < oldest->second.lastUse) oldest = it;
        histories.erase(oldest);
    }
    TemporalHistory& h = histories[desc.historyId];
    h.lastUse = now;
    return &h;
}

namespace {
// What a history's frames must share, and what their lighting was (TemporalPass).
std::string historyKey(const core::FrameDesc& d, std::uint64_t sceneGeneration) {
    return d.scene + '\n' + d.sky + '\n' + std::to_string(sceneGeneration) + '\n' +
           std::to_string(d.quality.renderScale);
}
std::string lightingKey(const core::FrameDesc& d) {
    std::string k;
    for (float v :
         {d.light.direction[0], d.light.direction[1], d.light.direction[2], d.light.color[0],
          d.light.color[1], d.light.color[2], d.light.intensity, float(d.pointLights.count),
          d.pointLights.intensity, d.pointLights.radius, d.exposure})
        k += std::to_string(v) + ',';
    return k;
}
}  // namespace

bool Renderer::Impl::lend(Slot& slot) {
    const core::FrameImage& out = slot.image;
    if (!lendPixels || !out.ok()) return false;
    bool any = false;
    for (std::size_t i = 0; i < out.stages.size(); ++i) {
        if (!out.stages[i].rgba32f.empty()) return false;
        any = any || slot.offsets[i] != kGpuJpeg;
    }
    if (!any || lentFrames() >= kMaxLentFrames ||
        lentBytes() + slot.pixels.size() + slot.nv12.size() > kMaxLentBytes)
        return false;
    slot.lent->store(true, std::memory_order_release);
    // One owner for the whole buffer; each stage's pointer shares it (aliasing constructor).
    const std::shared_ptr<const std::uint8_t> whole(
        slot.pixels.data(),
        [flag = slot.lent](const std::uint8_t*) { flag->store(false, std::memory_order_release); });
    for (std::size_t i = 0; i < out.stages.size(); ++i) {
        if (slot.offsets[i] == kNv12) {
            slot.image.stages[i].lentNv12 =
                std::shared_ptr<const std::uint8_t>(whole, slot.nv12.data());
            slot.image.stages[i].nv12Bytes = slot.nv12Bytes;
        } else if (isRgba(slot.offsets[i])) {
            slot.image.stages[i].lentRgba8 =
                std::shared_ptr<const std::uint8_t>(whole, whole.get() + slot.offsets[i]);
        }
    }
    return true;
}

void Renderer::Impl::complete(Slot& slot) {
    const auto t0 = std::chrono::steady_clock::now();
    core::FrameImage& out = slot.image;
    const bool lent = lend(slot);
    auto copyOut = [&slot](core::StageImage& img, std::size_t offset) {
        const std::uint8_t* p = slot.pixels.data() + offset;
        img.rgba8.assign(p, p + std::size_t(img.width) * img.height * 4);
        if (img.stage == Stage::Final && !img.rgba32f.empty())
            for (std::size_t k = 0; k < img.rgba8.size(); ++k)
                img.rgba32f[k] = img.rgba8[k] / 255.0f;
    };
    // Many large stages (all ten at 1080p: 83 MB) copy in parallel: one core's memcpy would
    // hold the render thread for several ms, memory bandwidth allows a few at once.
    std::size_t copyBytes = 0;
    for (std::size_t i = 0; i < out.stages.size(); ++i)
        if (isRgba(slot.offsets[i]) && !lent)
            copyBytes += std::size_t(out.stages[i].width) * out.stages[i].height * 4;
    const bool parallel = copyBytes >= kParallelCopyBytes;
    // Storage is taken here, from this thread's heap, so the copies only fill it.
    for (std::size_t i = 0; i < out.stages.size(); ++i)
        if (isRgba(slot.offsets[i]) && !lent)
            out.stages[i].rgba8.reserve(std::size_t(out.stages[i].width) * out.stages[i].height *
                                        4);
    std::vector<std::future<void>> copies;
    for (std::size_t i = 0; i < out.stages.size(); ++i) {
        core::StageImage& img = out.stages[i];
        if (slot.offsets[i] == kGpuJpeg) {
            std::string err;
            if (!JpegEncoder::finish(slot.jpeg, img.width, img.height, slot.jpegQuality,
                                     slot.jpegChroma, img.jpeg, err))
                out.error = err;
        } else if (slot.offsets[i] == kNv12) {
            if (!lent) img.nv12.assign(slot.nv12.data(), slot.nv12.data() + slot.nv12Bytes);
        } else if (lent) {
            // lend() pointed it at the readback memory already
        } else if (parallel && i + 1 < out.stages.size()) {
            try {
                copies.push_back(
                    std::async(std::launch::async, copyOut, std::ref(img), slot.offsets[i]));
            } catch (const std::system_error&) {
                copyOut(img, slot.offsets[i]);  // no thread to be had: copy here
            }
        } else {
            copyOut(img, slot.offsets[i]);
        }
    }
    for (auto& c : copies) c.get();
    const auto t1 = std::chrono::steady_clock::now();
    for (auto& [name, ms] : timer.collect(slot.spans)) {
        if (name != gl::GpuTimer::kFrameSpan) out.passes.push_back({name, ms});
        out.gpuTotalMs += ms;
    }
    if (!out.ok()) out.stages.clear();  // a lent buffer goes back with them
    out.readbackMs = msBetween(t0, t1);
    const auto t2 = std::chrono::steady_clock::now();
    out.cpuMs += msBetween(t0, t2);
    out.latencyMs = msBetween(slot.submitted, t2);
    slot.fence.reset();
    slot.busy = false;
    auto done = std::move(slot.done);
    slot.done = nullptr;
    core::FrameImage image = std::move(slot.image);
    slot.image = {};
    if (done) done(std::move(image));
}

std::size_t Renderer::Impl::poll(double waitMs) {
    std::size_t n = 0;
    while (!inFlight.empty()) {
        Slot& slot = *inFlight.front();
        // Only the first wait may sleep; the rest just look.
        const std::uint64_t timeout = n == 0 && waitMs > 0 ? std::uint64_t(waitMs * 1e6) : 0;
        if (!slot.fence.wait(timeout)) break;
        inFlight.pop_front();
        complete(slot);
        ++n;
    }
    return n;
}

void Renderer::Impl::submit(const core::FrameDesc& desc, FrameDone done) {
    const auto t0 = std::chrono::steady_clock::now();
    core::FrameImage out;
    out.frameId = ++frames;
    auto failNow = [&](std::string error) {
        timer.endFrame();  // a frame given up mid-way: its whole-frame span, if any, ends here
        timer.collect();
        out.stages.clear();
        out.error = std::move(error);
        out.cpuMs = out.latencyMs = msBetween(t0, std::chrono::steady_clock::now());
        if (done) done(std::move(out));
    };
    if (auto err = sanityError(desc); !err.empty()) return failNow(err);
    // A free slot: the ring is full only when the caller submits faster than the GPU finishes.
    while (inFlight.size() >= kFramesInFlight) poll(kWaitMs);
    // With fewer than kFramesInFlight busy and at most kMaxLentFrames lent, a free slot exists
    // or there is room for one more.
    Slot* slot = nullptr;
    for (auto& s : slots)
        if (s->free()) slot = s.get();
    if (!slot) {
        slots.push_back(std::make_unique<Slot>());
        slot = slots.back().get();
    }
    try {
        SceneGpu& sc = scene(desc.scene);
        SkyGpu& sk = sky(desc.sky);
        const int smSize = desc.quality.shadowMapSize;
        TemporalHistory* history = historyFor(desc);
        // A frame without a history of its own is not jittered: it is one frame, centred.
        const std::optional<glm::vec2> jitter =
            history && desc.historyId ? std::optional(temporalJitter(history->frames))
                                      : std::nullopt;
        FrameSetup setup =
            makeFrameSetup(desc, sc.bounds(), sc.focusBounds(), sk.sh, float(smSize), jitter);
        StageSet wanted;
        for (Stage s : desc.stages) wanted.set(static_cast<std::size_t>(s));
        static const SkyGpu::Directions kOff;
        const SkyGpu::Directions& split =
            desc.quality.skyOcclusion ? sk.directions(desc.quality.skyOcclusionDirections) : kOff;
        const gpu::SkyOcclusionUniforms skyOcclusion =
            skyOcclusionUniforms(desc.quality, sc.bounds(), split.dirs, split.powers);
        // Supersampled: rendered at the viewport's size (ss x the frame's), filtered down by
        // the final and view passes, which write the frame's size.
        timer.beginFrame(desc.timePasses);
        const FrameContext frame{
            .setup = setup,
            .scene = sc,
            .sky = sk,
            .skyOcclusion = skyOcclusion,
            .quality = desc.quality,
            .computeRaster = useComputeRaster(desc.quality.raster),
            .wanted = wanted,
            .timer = timer,
            .history = history,
            .historyReset = desc.historyReset || desc.historyId == 0,
            .lighting = history ? lightingKey(desc) : std::string(),
            .historyKey = history ? historyKey(desc, sc.generation()) : std::string()};
        pipeline->execute(frame);
        const bool wantFloat = desc.format == core::ImageFormat::Exr;
        const bool gpuEncode = gpuJpegOn && desc.format == core::ImageFormat::Jpeg &&
                               JpegEncoder::fits(desc.width, desc.height, desc.jpegChroma);
        // An H.264 frame's final stage leaves the GPU as NV12 (validate() made its size even).
        const bool gpuNv12 = pipeline->available(PassId::Nv12) && core::isVideo(desc.format);
        // Every 8-bit view has the frame's size: one buffer holds all the stages read back
        // (a GPU-encoded final takes no room in it).
        const std::size_t stageBytes = std::size_t(desc.width) * desc.height * 4;
        std::size_t readStages = 0;
        for (Stage s : desc.stages) readStages += !(s == Stage::Final && (gpuEncode || gpuNv12));
        const std::size_t pixelBytes = stageBytes * readStages;
        // A buffer grows to the frame, and shrinks again once the frames are far smaller: after
        // one 4096² frame a stream of small ones must not keep its 64 MiB per slot.
        const auto fit = [](gl::ReadbackBuffer& b, std::size_t bytes) {
            if (b.size() >= bytes && b.size() <= 4 * bytes + (1u << 20)) return;
            b = {};
            if (bytes > 0) b = gl::ReadbackBuffer::create(bytes);
        };
        fit(slot->pixels, pixelBytes);
        const std::size_t jpegBytes =
            gpuEncode ? JpegEncoder::outputBytes(desc.width, desc.height, desc.jpegChroma) : 0;
        fit(slot->jpeg, jpegBytes);
        slot->nv12Bytes = gpuNv12 ? Nv12Pass::layout(desc.width, desc.height).bytes() : 0;
        fit(slot->nv12, slot->nv12Bytes);
        if (!readFbo) readFbo = gl::Framebuffer::create();
        slot->offsets.clear();
        std::size_t nextOffset = 0;
        for (std::size_t i = 0; i < desc.stages.size(); ++i) {
            const Stage s = desc.stages[i];
            core::StageImage img;
            img.stage = s;
            // One view target serves every non-final stage: each view runs right before its
            // copy is queued, and GL keeps the two in order.
            const gl::Texture& view = pipeline->displayView(frame, s);
            img.width = view.width();
            img.height = view.height();
            if (s == Stage::Final && gpuEncode) {
                pipeline->output(PassId::Jpeg, frame,
                                 {.stage = s,
                                  .source = &view,
                                  .out = &slot->jpeg,
                                  .jpegQuality = desc.jpegQuality,
                                  .jpegChroma = desc.jpegChroma});
                slot->offsets.push_back(kGpuJpeg);
            } else if (s == Stage::Final && gpuNv12) {
                pipeline->output(PassId::Nv12, frame,
                                 {.stage = s, .source = &view, .out = &slot->nv12});
                slot->offsets.push_back(kNv12);
            } else {
                gl::readPixelsAsync(readFbo, view, slot->pixels, nextOffset);
                slot->offsets.push_back(nextOffset);
                nextOffset += stageBytes;
            }
            if (wantFloat) readRaw(s, setup, img);
            out.stages.push_back(std::move(img));
        }
        out.triangles = pipeline->trianglesDrawn();
        timer.endFrame();
        slot->fence = gl::Fence::insert();
        slot->spans = timer.detach();
        slot->jpegQuality = desc.jpegQuality;
        slot->jpegChroma = desc.jpegChroma;
    } catch (const std::exception& e) {
        return failNow(e.what());
    }
    slot->busy = true;
    slot->submitted = t0;
    out.cpuMs = msBetween(t0, std::chrono::steady_clock::now());
    slot->image = std::move(out);
    slot->done = std::move(done);
    inFlight.push_back(slot);
}

void Renderer::submit(const core::FrameDesc& desc, FrameDone done) {
    // Every pass sees the accumulation the frame gets (off or taa), never auto.
    if (desc.quality.temporal != core::Temporal::Auto) return mImpl->submit(desc, std::move(done));
    core::FrameDesc resolved = desc;
    resolved.quality.temporal = core::temporalOf(desc);
    mImpl->submit(resolved, std::move(done));
}

std::size_t Renderer::poll(double waitMs) {
    return mImpl->poll(waitMs);
}
std::size_t Renderer::framesInFlight() const {
    return mImpl->inFlight.size();
}
std::size_t Renderer::maxFramesInFlight() const {
    return kFramesInFlight;
}
std::size_t Renderer::framesLent() const {
    return mImpl->lentFrames();
}

bool Renderer::setLendPixels(bool on) {
    mImpl->lendPixels = on;
    return on;
}

void Renderer::dropHistory(std::uint64_t id) {
    mImpl->histories.erase(id);
}

std::uint64_t Renderer::historyBytes() const {
    std::uint64_t n = mImpl->stillHistory.bytes();
    for (const auto& [id, h] : mImpl->histories) n += h.bytes();
    return n;
}

bool Renderer::setGpuJpeg(bool on) {
    mImpl->gpuJpegOn = on && mImpl->pipeline->available(PassId::Jpeg);
    return mImpl->gpuJpegOn;
}

core::FrameImage Renderer::render(const core::FrameDesc& desc) {
    core::FrameImage result;
    bool finished = false;
    submit(desc, [&](core::FrameImage img) {
        result = std::move(img);
        finished = true;
    });
    while (!finished) mImpl->poll(Impl::kWaitMs);
    return result;
}

}  // namespace bodhi::render
