#include "renderer/Pipeline.h"

#include <algorithm>

#include "renderer/EnvBrdf.h"
#include "renderer/jpeg/JpegEncoder.h"
#include "renderer/passes/GBufferPass.h"
#include "renderer/passes/LightCullPass.h"
#include "renderer/passes/ScreenPass.h"
#include "renderer/passes/ShadowMomentsPass.h"
#include "renderer/passes/SkyVisibilityPass.h"
#include "renderer/passes/TemporalPass.h"
#include "renderer/passes/ViewPass.h"
#include "renderer/video/Nv12Pass.h"

namespace bodhi::render {
using core::Stage;

namespace {

/// The GPU JPEG encoder as an output row: encodes the request's view into its stream buffer.
class JpegRow final : public RecordedPass {
public:
    void record(const PassContext& ctx) override {
        const OutputRequest& r = *ctx.request;
        mEncoder.encode(*r.source, r.jpegQuality, r.jpegChroma, *r.out);
    }

private:
    JpegEncoder mEncoder;
};

/// The NV12 conversion of the H.264 path as an output row.
class Nv12Row final : public RecordedPass {
public:
    void record(const PassContext& ctx) override {
        mPass.run(*ctx.request->source, *ctx.request->out);
    }

private:
    Nv12Pass mPass;
};

/// The one place a row's recorder kind becomes its pass object.
std::unique_ptr<RecordedPass> makePass(const PassInfo& row) {
    switch (row.recorder) {
        case Recorder::Screen:
            return std::make_unique<ScreenPass>(row);
        case Recorder::GBuffer:
            return std::make_unique<GBufferPass>();
        case Recorder::ShadowMoments:
            return std::make_unique<ShadowMomentsPass>();
        case Recorder::SkyVisibility:
            return std::make_unique<SkyVisibilityPass>();
        case Recorder::LightCull:
            return std::make_unique<LightCullPass>();
        case Recorder::View:
            return std::make_unique<ViewPass>(row);
        case Recorder::Jpeg:
            return std::make_unique<JpegRow>();
        case Recorder::Nv12:
            return std::make_unique<Nv12Row>();
        case Recorder::Temporal:
            return std::make_unique<TemporalPass>();
    }
    return nullptr;
}

GLenum pooledFormat(Format f) {
    switch (f) {
        case Format::Rgba16f:
            return GL_RGBA16F;
        case Format::Rgba8:
            return GL_RGBA8;
        default:
            throw gl::GlError("a pooled resource must be RGBA16F or RGBA8");
    }
}

/// The row whose pass holds a resource: its writer, or for a session's history (written by an
/// earlier frame) the row that reads it.
constexpr std::size_t writerOf(Resource r) {
    for (std::size_t i = 0; i < kPassCount; ++i)
        if (kPasses[i].writes.has(r)) return i;
    for (std::size_t i = 0; i < kPassCount; ++i)
        if (kPasses[i].reads.has(r)) return i;
    return kPassCount;
}

}  // namespace

Pipeline::Pipeline(bool gpuJpeg)
    : mFrameUbo(gl::Buffer::create(sizeof(gpu::FrameUniforms))),
      mSkyUbo(gl::Buffer::create(sizeof(gpu::SkyOcclusionUniforms))) {
    auto noise = ssaoNoise();
    mNoise = gl::Texture::create2D(GL_RG16F, gpu::kNoiseSize, gpu::kNoiseSize);
    mNoise.setFilter(GL_NEAREST, GL_NEAREST);
    mNoise.upload(noise.data(), GL_RG, GL_FLOAT);
    const EnvBrdfTable brdf = envBrdfTable();
    mEnvBrdf = gl::Texture::create2D(GL_RG32F, brdf.size, brdf.size);
    mEnvBrdf.setFilter(GL_LINEAR, GL_LINEAR);
    mEnvBrdf.upload(brdf.texels.data(), GL_RG, GL_FLOAT);
    for (const PassInfo& row : kPasses) {
        if (row.id == PassId::Jpeg && !gpuJpeg) {
            mMissing[index(row.id)] = "disabled";
            continue;
        }
        if (row.phase == Phase::Frame) {
            mPasses[index(row.id)] = makePass(row);  // a frame row that does not build is fatal
            continue;
        }
        // An output row that does not build leaves its work to the CPU.
        try {
            mPasses[index(row.id)] = makePass(row);
        } catch (const std::exception& e) {
            mMissing[index(row.id)] = e.what();
        }
    }
}

Pipeline::~Pipeline() = default;

PassContext Pipeline::context(const FrameContext& f) {
    return {.frame = f,
            .facts = mFacts,
            .width = mWidth,
            .height = mHeight,
            .outputWidth = mOutputWidth,
            .outputHeight = mOutputHeight,
            .cameraLevels = mCameraLevels,
            .lightLevels = mLightLevels,
            .raster = mRaster};
}

const gl::Texture& Pipeline::texture(Resource asked, const FrameContext& f) const {
    const Resource r = mAlias[static_cast<std::size_t>(asked)];
    const ResourceInfo& info = resourceInfo(r);
    switch (info.storage) {
        case Storage::Input:
            switch (r) {
                case Resource::Sky:
                    return f.sky.cube;
                case Resource::Irradiance:
                    return f.sky.irradiance;
                case Resource::SkyBackground:
                    return f.sky.background;
                case Resource::Noise:
                    return mNoise;
                case Resource::EnvBrdf:
                    return mEnvBrdf;
                case Resource::Shown:
                    if (mShown) return *mShown;
                    break;
                default:
                    break;
            }
            break;
        case Storage::Pass:
        case Storage::Session:
            if (const auto* t = mPasses[writerOf(r)]->target(r)) return *t;
            break;
        case Storage::Pooled:
            return mPool[static_cast<std::size_t>(r)].texture;
        case Storage::Output:
            break;
    }
    throw gl::GlError("resource '" + std::string(info.name) + "' is not a texture");
}

const void* Pipeline::object(Resource r, const FrameContext& f) const {
    if (resourceInfo(r).format == Format::Buffer) return mPasses[writerOf(r)].get();
    return &texture(r, f);
}

const PooledTarget* Pipeline::pooledWrite(const PassInfo& row, const PassContext& ctx) {
    if (!row.writes.any()) return nullptr;
    const ResourceInfo& info = resourceInfo(row.writes.first());
    if (info.storage != Storage::Pooled) return nullptr;
    int w = ctx.width, h = ctx.height;
    if (info.extent == Extent::Output) {
        w = ctx.outputWidth;
        h = ctx.outputHeight;
    } else if (info.extent == Extent::SkyTraced) {
        const int s = ctx.facts.skyOcclusionScale;
        w = (w + s - 1) / s;
        h = (h + s - 1) / s;
    }
    PooledTarget& t = mPool[static_cast<std::size_t>(info.id)];
    if (!t.texture || t.texture.width() != w || t.texture.height() != h) {
        t.texture = gl::Texture::create2D(pooledFormat(info.format), w, h);
        t.texture.setFilter(GL_LINEAR, GL_LINEAR);
        t.fbo = gl::Framebuffer::create();
        t.fbo.attach(GL_COLOR_ATTACHMENT0, t.texture);
        t.fbo.finish(1, std::string(info.name));
        gl::label(t.texture, std::string(info.name));
        gl::label(t.fbo, std::string(info.name));
    }
    return &t;
}

void Pipeline::run(const PassInfo& row, PassContext ctx, BarrierTracker& barriers) {
    const FrameContext& f = ctx.frame;
    const auto objectOf = [&](Resource r) { return object(r, f); };
    RecordedPass& pass = *mPasses[index(row.id)];
    pass.resize(ctx);
    ctx.target = pooledWrite(row, ctx);
    if (barriers.needed(row, objectOf)) {
        gl::computeBarrier();
        barriers.barrier();
    }
    for (std::size_t i = 0; i < kResourceCount; ++i) {
        const auto r = static_cast<Resource>(i);
        if (!row.reads.has(r)) continue;
        if (resourceInfo(r).format == Format::Buffer)
            mPasses[writerOf(r)]->bindBuffers(r);
        else
            gl::bindTexture(textureUnit(r), texture(r, f));
    }
    f.timer.begin(std::string(row.name));
    pass.record(ctx);
    f.timer.end();
    barriers.ran(row, passWrites(row, ctx.facts), objectOf);
    pass.recorded(ctx);
}

void Pipeline::execute(const FrameContext& f) {
    const core::Quality& q = f.quality;
    const bool skyOn = f.skyOcclusion.params.w > 0.5f;
    mFacts = {.computePasses = q.computePasses,
              .computeRaster = f.computeRaster,
              .skyOcclusion = skyOn,
              .skyOcclusionScale = std::max(int(f.skyOcclusion.grid.x), 1),
              .temporal = q.temporal == core::Temporal::Taa};
    // The passes render at the viewport's size (supersampled: ss x the asked size; temporally
    // upscaled: render_scale x it) and the output-size rows write the asked size.
    mWidth = int(f.setup.uniforms.viewport.x);
    mHeight = int(f.setup.uniforms.viewport.y);
    mOutputWidth = f.setup.outputWidth;
    mOutputHeight = f.setup.outputHeight;
    // Levels of detail: triangles near the target area in pixels, for the camera and the map.
    mCameraLevels = f.scene.lodLevels(f.setup.cameraLod, f.setup.lodPixels);
    mLightLevels = f.scene.lodLevels(f.setup.lightLod, f.setup.lodPixels);

    const PassSet passes = passesFor(f.wanted, unreadWith(skyOn));
    for (std::size_t i = 0; i < kResourceCount; ++i) mAlias[i] = Resource(i);
    for (const PassInfo& p : kPasses)
        if (passes[index(p.id)] && p.hasSkippedAlias && skipped(p, mFacts))
            mAlias[static_cast<std::size_t>(p.writes.first())] = p.skippedAlias;

    gpu::FrameUniforms u = f.setup.uniforms;
    u.ssaoStrength = skyOn ? 0.0f : 1.0f;  // the ambient's occlusion comes from one of the two
    u.tilesX = float(LightCullPass::tiles(mWidth));
    u.tilesY = float(LightCullPass::tiles(mHeight));
    u.material.x = f.scene.hasEmissiveOrOcclusion() ? 1.0f : 0.0f;
    mFrameUbo.upload(&u, sizeof(u));
    gl::bindUniformBlock(gpu::kUboFrame, mFrameUbo);
    mSkyUbo.upload(&f.skyOcclusion, sizeof(f.skyOcclusion));
    gl::bindUniformBlock(gpu::kUboSkyOcclusion, mSkyUbo);

    mTrianglesDrawn = 0;
    if (passes[index(PassId::GBuffer)])
        for (const auto& r : f.scene.ranges(mCameraLevels)) mTrianglesDrawn += r.count;
    // Barriers only where a pass depends on an earlier one (BarrierTracker): passes that need
    // nothing of each other's (shadow and sky occlusion; diffuse, specular, reflection and the
    // light cull) run without the GPU draining between them.
    BarrierTracker barriers;
    const PassContext ctx = context(f);
    for (const PassInfo& p : kPasses) {
        if (!passes[index(p.id)] || skipped(p, mFacts)) continue;
        if (p.reusable && !mNoReuse[index(p.id)] && mPasses[index(p.id)]->current(ctx)) continue;
        run(p, ctx, barriers);
    }
    if (barriers.pending()) gl::computeBarrier();  // for the views, the encoder and readback
}

const gl::Texture* Pipeline::output(PassId id, const FrameContext& f, OutputRequest request) {
    const PassInfo& row = passInfo(id);
    if (row.phase != Phase::Output || !available(id))
        throw gl::GlError("no output row '" + std::string(row.name) + "' here");
    PassContext ctx = context(f);
    ctx.request = &request;
    mShown = request.source;
    BarrierTracker barriers;
    run(row, ctx, barriers);
    mShown = nullptr;
    // What it wrote is read next by the readback or an encoder.
    if (barriers.pending()) gl::computeBarrier();
    const Resource w = row.writes.first();
    return resourceInfo(w).storage == Storage::Pooled ? &mPool[static_cast<std::size_t>(w)].texture
                                                      : nullptr;
}

const gl::Texture& Pipeline::displayView(const FrameContext& f, Stage s) {
    if (s == Stage::Final) return stageBuffer(s);
    return *output(PassId::View, f, {.stage = s, .source = &stageBuffer(s)});
}

const gl::Texture& Pipeline::stageBuffer(Stage s) const {
    const Resource r = stageResource(s);
    const ResourceInfo& info = resourceInfo(r);
    if (info.storage == Storage::Pooled) return mPool[static_cast<std::size_t>(r)].texture;
    return *mPasses[writerOf(r)]->target(r);
}

}  // namespace bodhi::render
