#include "renderer/Renderer.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "renderer/Pipeline.h"
#include "renderer/SkyGpu.h"
#include "renderer/gl/EglContext.h"
#include "renderer/scene/Environment.h"
#include "renderer/scene/SceneLibrary.h"

#ifndef BODHI_ASSET_DIR
#define BODHI_ASSET_DIR ""
#endif

namespace bodhi::render {
namespace fs = std::filesystem;
using protocol::Stage;

std::string resolveAssetDir(const std::string& fromOptions) {
    if (!fromOptions.empty()) return fromOptions;
    if (const char* env = std::getenv("BODHI_ASSETS"); env && *env) return env;
    return BODHI_ASSET_DIR;
}

namespace {

bool finite3(const protocol::Vec3& v) {
    return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

// Defence in depth: protocol/ validates for users; the renderer still refuses what would break it.
std::string sanityError(const protocol::FrameDesc& d) {
    if (d.width < 16 || d.height < 16 || d.width > protocol::kMaxImageSide ||
        d.height > protocol::kMaxImageSide)
        return "image size must be 16.." + std::to_string(protocol::kMaxImageSide) + " per side";
    if (d.stages.empty()) return "no stage asked";
    if (d.camera) {
        const auto& c = *d.camera;
        if (!finite3(c.eye) || !finite3(c.target) || !finite3(c.up) || !std::isfinite(c.fovDeg) ||
            c.fovDeg <= 1 || c.fovDeg >= 170 || !(c.nearPlane > 0) || !(c.farPlane > c.nearPlane) ||
            !std::isfinite(c.farPlane))
            return "camera is degenerate or not finite";
        protocol::Vec3 dv{c.target[0] - c.eye[0], c.target[1] - c.eye[1], c.target[2] - c.eye[2]};
        if (std::abs(dv[0]) + std::abs(dv[1]) + std::abs(dv[2]) < 1e-7f)
            return "camera eye equals target";
    }
    if (!finite3(d.light.direction) || !finite3(d.light.color) ||
        !std::isfinite(d.light.intensity) || !std::isfinite(d.exposure) || !(d.exposure > 0))
        return "light or exposure is not finite";
    const auto& q = d.quality;
    if (q.shadowMapSize < 16 || q.shadowMapSize > 8192)
        return "quality.shadow_map_size out of range";
    return {};
}

}  // namespace

struct Renderer::Impl {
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
    };
    std::map<std::string, Uploaded> scenes;
    std::uint64_t useClock = 0;
    std::map<std::string, SkyGpu> skies;
    std::map<std::string, std::string> skyPaths;
    gl::GpuTimer timer;
    gl::Framebuffer readFbo{gl::NoCreate};
    std::uint64_t frames = 0;
    protocol::RendererInfo info;

    explicit Impl(const RendererOptions& o)
        : options(o),
          assetDir(resolveAssetDir(o.assetDir)),
          context(o.gpuIndex),
          library(std::make_shared<scene::SceneLibrary>(o.sceneLimits, o.sceneCacheBytes)) {
        info.glRenderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
        info.glVendor = reinterpret_cast<const char*>(glGetString(GL_VENDOR));
        info.glVersion = reinterpret_cast<const char*>(glGetString(GL_VERSION));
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
            for (const auto& [name, path] : scene::scenesInFolder(o.scenesDir, &skipped))
                if (name != "default") library->add(name, path);
            for (const auto& s : skipped)
                std::fprintf(stderr, "bodhi: %s not served: another file has the same name\n",
                             s.c_str());
        }
        info.sceneLimits = o.sceneLimits;
        std::weak_ptr<scene::SceneLibrary> weak = library;
        info.sceneList = [weak] {
            auto lib = weak.lock();
            return lib ? lib->list() : std::vector<protocol::SceneEntry>{};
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
        pipeline = std::make_unique<Pipeline>();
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

    bool useComputeRaster(protocol::Raster r) const {
        return r == protocol::Raster::Compute ||
               (r == protocol::Raster::Auto && pipeline->rasterAtomic64());
    }

    SceneGpu& scene(const std::string& name) {
        auto it = scenes.find(name);
        if (it != scenes.end()) {
            it->second.lastUse = ++useClock;
            return *it->second.gpu;
        }
        // Waits only if the worker has not finished parsing it yet.
        auto cpu = library->get(name);
        Uploaded up;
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
                return skies[name] = uploadSky(scene::constantLatLong(glm::vec3(0.5f)));
            }
            throw scene::SceneError("unknown sky '" + name + "'");
        }
        auto env = scene::loadLatLongExr(p->second);
        if (options.log && env.clampedTexels)
            std::fprintf(stderr,
                         "bodhi: sky '%s': %d texels clamped (negative, non-finite or > fp16)\n",
                         name.c_str(), env.clampedTexels);
        return skies[name] = uploadSky(env);
    }
};

Renderer::Renderer(const RendererOptions& options) : mImpl(std::make_unique<Impl>(options)) {}
Renderer::~Renderer() = default;

protocol::RendererInfo Renderer::info() const {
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

protocol::Camera Renderer::framingCamera(const std::string& scene) {
    return render::framingCamera(mImpl->scene(scene).focusBounds());
}

void Renderer::setShadowCache(bool on) {
    mImpl->pipeline->setMomentsCache(on);
}

protocol::FrameImage Renderer::render(const protocol::FrameDesc& desc) {
    auto t0 = std::chrono::steady_clock::now();
    protocol::FrameImage out;
    out.frameId = ++mImpl->frames;
    if (auto err = sanityError(desc); !err.empty()) {
        out.error = err;
        return out;
    }
    try {
        SceneGpu& sc = mImpl->scene(desc.scene);
        SkyGpu& sk = mImpl->sky(desc.sky);
        const int smSize = desc.quality.shadowMapSize;
        FrameSetup setup =
            makeFrameSetup(desc, sc.bounds(), sc.focusBounds(), sk.sh, float(smSize));
        StageSet wanted;
        for (Stage s : desc.stages) wanted.set(static_cast<std::size_t>(s));
        const bool compute = desc.quality.computePasses;
        mImpl->pipeline->execute(setup, sc, sk.cube, desc.width, desc.height, smSize, compute,
                                 mImpl->useComputeRaster(desc.quality.raster), wanted,
                                 mImpl->timer);
        const bool wantFloat = desc.format == protocol::ImageFormat::Exr;
        // Wait for the GPU first, so readbackMs measures the transfers (and the tiny view passes)
        // rather than the frame, whose GPU time is in passes; the readback would wait anyway.
        glFinish();
        if (!mImpl->readFbo) mImpl->readFbo = gl::Framebuffer::create();
        double readMs = 0;
        for (Stage s : desc.stages) {
            protocol::StageImage img;
            img.stage = s;
            // One view target serves every non-final stage: each view runs right before its copy
            // (~0.03 ms at 1080p on an H100).
            const gl::Texture& view = mImpl->pipeline->displayView(s, compute, mImpl->timer);
            img.width = view.width();
            img.height = view.height();
            auto r0 = std::chrono::steady_clock::now();
            img.rgba8.resize(std::size_t(img.width) * img.height * 4);
            // glReadPixels from an RGBA8 attachment is the driver's fast path (PIPELINE.md).
            mImpl->readFbo.attach(GL_COLOR_ATTACHMENT0, view);
            glNamedFramebufferReadBuffer(mImpl->readFbo.get(), GL_COLOR_ATTACHMENT0);
            glBindFramebuffer(GL_READ_FRAMEBUFFER, mImpl->readFbo.get());
            glPixelStorei(GL_PACK_ALIGNMENT, 4);
            glReadnPixels(0, 0, img.width, img.height, GL_RGBA, GL_UNSIGNED_BYTE,
                          GLsizei(img.rgba8.size()), img.rgba8.data());
            glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
            if (wantFloat) {
                const gl::Texture& raw = mImpl->pipeline->stageBuffer(s);
                int w = raw.width(), h = raw.height();
                std::vector<float> buf(std::size_t(w) * h * 4, 0.0f);
                if (s == Stage::Depth) {
                    // z/w in R, linear view depth in G: the raw depth and what SSAO uses.
                    std::vector<float> d(std::size_t(w) * h);
                    // D24S8 on the hardware path, R32F on the compute path.
                    GLenum fmt = raw.format() == GL_R32F ? GL_RED : GL_DEPTH_COMPONENT;
                    glGetTextureImage(raw.get(), 0, fmt, GL_FLOAT, GLsizei(d.size() * 4), d.data());
                    float n = setup.camera.nearPlane, f = setup.camera.farPlane;
                    for (std::size_t i = 0; i < d.size(); ++i) {
                        float z = d[i] * 2 - 1;
                        buf[i * 4] = d[i];
                        buf[i * 4 + 1] = d[i] >= 1.0f ? f : 2 * n * f / (f + n - z * (f - n));
                        buf[i * 4 + 3] = 1;
                    }
                } else if (s == Stage::Final) {
                    for (std::size_t i = 0; i < img.rgba8.size(); ++i)
                        buf[i] = img.rgba8[i] / 255.0f;
                } else {
                    glGetTextureImage(raw.get(), 0, GL_RGBA, GL_FLOAT, GLsizei(buf.size() * 4),
                                      buf.data());
                }
                if (s !=
                    Stage::Final) {  // GL rows are bottom-up; the display view was flipped already
                    std::vector<float> row(std::size_t(w) * 4);
                    for (int y = 0; y < h / 2; ++y) {
                        float* a = &buf[std::size_t(y) * w * 4];
                        float* b = &buf[std::size_t(h - 1 - y) * w * 4];
                        std::copy(a, a + w * 4, row.data());
                        std::copy(b, b + w * 4, a);
                        std::copy(row.data(), row.data() + w * 4, b);
                    }
                }
                img.rgba32f = std::move(buf);
                img.rawWidth = w;
                img.rawHeight = h;
            }
            readMs +=
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - r0)
                    .count();
            out.stages.push_back(std::move(img));
        }
        out.readbackMs = readMs;
        for (auto& [name, ms] : mImpl->timer.collect()) {
            out.passes.push_back({name, ms});
            out.gpuTotalMs += ms;
        }
    } catch (const std::exception& e) {
        mImpl->timer.collect();
        out.stages.clear();
        out.error = e.what();
    }
    out.cpuMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

}  // namespace bodhi::render
