#include "renderer/Pipeline.h"

#include <algorithm>

#include "renderer/EnvBrdf.h"
#include "renderer/shaders/ShadingMath.h"

namespace bodhi::render {
using protocol::Stage;

namespace {
// The scale sky occlusion is traced at: the knob's (validated with the desc; never below 1, it
// divides the size), or 1 with sky occlusion off, where the traced pass writes 1 at every pixel.
// At 1 the traced texture is the sky occlusion: no up pass.
int skyOcclusionScale(const FrameContext& f) {
    return f.skyOcclusion.params.w > 0.5f ? std::max(f.skyOcclusionScale, 1) : 1;
}
bool skyUpsampled(const FrameContext& f) { return skyOcclusionScale(f) > 1; }

bool fourMoments(const gpu::FrameUniforms& u) {
    return u.shadowFilter > 0.5f;  // EVSM
}
// A texel no occluder covers: the moments of the far end of the light's range (fully lit).
glm::vec4 emptyMoments(const gpu::FrameUniforms& u) {
    return gpu::shadowMomentsFromDepth(1.0f, 0.0f, 0.0f, u.shadowFilter, u.evsmExponent);
}
}  // namespace

Pipeline::Pipeline()
    : mFrameUbo(gl::Buffer::create(sizeof(gpu::FrameUniforms))),
      mSkyUbo(gl::Buffer::create(sizeof(gpu::SkyOcclusionUniforms))),
      mShadow(passInfo(PassId::Shadow), GL_RGBA16F),
      mSkyOcclusion(passInfo(PassId::SkyOcclusion), GL_RGBA16F),
      mSkyOcclusionUp(passInfo(PassId::SkyOcclusionUp), GL_RGBA16F),
      mDiffuse(passInfo(PassId::Diffuse), GL_RGBA16F),
      mSpecular(passInfo(PassId::Specular), GL_RGBA16F),
      mReflection(passInfo(PassId::Reflection), GL_RGBA16F),
      mComposite(passInfo(PassId::Composite), GL_RGBA16F),
      mSsaoRaw(passInfo(PassId::SsaoRaw), GL_RGBA16F),
      mSsao(passInfo(PassId::Ssao), GL_RGBA16F),
      mGrade(passInfo(PassId::PostGrade), GL_RGBA16F),
      mFinal(passInfo(PassId::Final), GL_RGBA8, true),
      mView("view", "view.glsl", GL_RGBA8, true) {
    auto noise = ssaoNoise();
    mNoise = gl::Texture::create2D(GL_RG16F, gpu::kNoiseSize, gpu::kNoiseSize);
    mNoise.setFilter(GL_NEAREST, GL_NEAREST);
    mNoise.upload(noise.data(), GL_RG, GL_FLOAT);
    const EnvBrdfTable brdf = envBrdfTable();
    mEnvBrdf = gl::Texture::create2D(GL_RG32F, brdf.size, brdf.size);
    mEnvBrdf.setFilter(GL_LINEAR, GL_LINEAR);
    mEnvBrdf.upload(brdf.texels.data(), GL_RG, GL_FLOAT);
}

const gl::Texture& Pipeline::texture(Resource r, const FrameContext& f) const {
    switch (r) {
        case Resource::Depth:
            return mGBuffer.depth();
        case Resource::Normals:
            return mGBuffer.normals();
        case Resource::Albedo:
            return mGBuffer.albedo();
        case Resource::Emissive:
            return mGBuffer.emissive();
        case Resource::ShadowMoments:
            return mMoments.moments();
        case Resource::Shadow:
            return mShadow.output();
        case Resource::Diffuse:
            return mDiffuse.output();
        case Resource::Specular:
            return mSpecular.output();
        case Resource::Reflection:
            return mReflection.output();
        case Resource::Composite:
            return mComposite.output();
        case Resource::SsaoRaw:
            return mSsaoRaw.output();
        case Resource::Ssao:
            return mSsao.output();
        case Resource::Graded:
            return mGrade.output();
        case Resource::Final:
            return mFinal.output();
        case Resource::Sky:
            return f.skyCube;
        case Resource::Irradiance:
            return f.irradianceMap;
        case Resource::Noise:
            return mNoise;
        case Resource::SkyVisibility:
            return mSkyMaps.maps();
        case Resource::SkyOcclusionRaw:
            return mSkyOcclusion.output();
        case Resource::SkyOcclusion:
            return skyUpsampled(f) ? mSkyOcclusionUp.output() : mSkyOcclusion.output();
        case Resource::SkyBackground:
            return f.skyBackground;
        case Resource::EnvBrdf:
            return mEnvBrdf;
        case Resource::LightTiles:
            break;  // storage buffers, bound by bindReads
    }
    return mFinal.output();
}

const void* Pipeline::object(Resource r, const FrameContext& f) const {
    if (r == Resource::LightTiles) return &mLightCull;  // its storage buffers
    return &texture(r, f);
}

void Pipeline::bindReads(Resources reads, const FrameContext& f) {
    for (std::size_t i = 0; i < kResourceCount; ++i) {
        const auto r = static_cast<Resource>(i);
        if (!reads.has(r)) continue;
        if (r == Resource::LightTiles)
            mLightCull.bindBuffers();
        else
            gl::bindTexture(textureUnit(r), texture(r, f));
    }
}

void Pipeline::resize(const FrameContext& f) {
    mGBuffer.resize(f.width, f.height);
    mMoments.resize(f.shadowMapSize, fourMoments(f.setup.uniforms));
    mLightCull.resize(f.width, f.height);
    for (ScreenPass* p : {&mShadow, &mDiffuse, &mSpecular, &mReflection, &mComposite, &mSsaoRaw,
                          &mSsao, &mGrade})
        p->resize(f.width, f.height);
    // Sky occlusion: one traced pixel per scale x scale (the up pass fills in the rest).
    const int s = skyOcclusionScale(f);
    mSkyOcclusion.resize((f.width + s - 1) / s, (f.height + s - 1) / s);
    if (skyUpsampled(f)) mSkyOcclusionUp.resize(f.width, f.height);
    mSkyOcclusion.setInt("uSkyScale", s);
    mSkyOcclusionUp.setInt("uSkyScale", s);
    // The output-size passes: each of their pixels filters supersample² rendered ones.
    const int ss = std::max(int(f.setup.uniforms.supersample), 1);
    mFinal.resize(f.width / ss, f.height / ss);
    mView.resize(f.width / ss, f.height / ss);
}

Pipeline::MomentsKey Pipeline::momentsKey(const FrameContext& f,
                                          const std::vector<int>& lightLevels) const {
    const gpu::FrameUniforms& u = f.setup.uniforms;
    const float exponent = fourMoments(u) ? u.evsmExponent : 0.0f;
    return {f.scene.generation(), f.shadowMapSize, u.shadowFilter, exponent,
            u.lightViewProj,      f.computeRaster, lightLevels};
}

void Pipeline::run(PassId pass, const FrameContext& f, const std::vector<int>& cameraLevels,
                   const std::vector<int>& lightLevels) {
    const bool compute = f.computePasses;
    switch (pass) {
        case PassId::GBuffer:
            if (f.computeRaster)
                mGBuffer.executeCompute(f.scene, cameraLevels, f.setup.uniforms.viewProj, mRaster);
            else
                mGBuffer.execute(f.scene, cameraLevels);
            break;
        case PassId::ShadowMoments:
            if (f.computeRaster)
                mMoments.executeCompute(f.scene, lightLevels, f.setup.uniforms.lightViewProj,
                                        f.setup.shadowDepthMap, mRaster);
            else
                mMoments.execute(f.scene, lightLevels, emptyMoments(f.setup.uniforms));
            break;
        case PassId::SkyVisibility:
            mSkyMaps.execute(f.scene, int(f.skyOcclusion.params.x), f.skyOcclusionSize);
            break;
        case PassId::SkyOcclusion:
            mSkyOcclusion.execute(compute);
            break;
        case PassId::SkyOcclusionUp:
            mSkyOcclusionUp.execute(compute);
            break;
        case PassId::LightCull:
            mLightCull.upload(f.setup.lights);
            mLightCull.execute();
            break;
        case PassId::Shadow:
            mShadow.execute(compute);
            break;
        case PassId::Diffuse:
            mDiffuse.execute(compute);
            break;
        case PassId::Specular:
            mSpecular.execute(compute);
            break;
        case PassId::Reflection:
            mReflection.execute(compute);
            break;
        case PassId::Composite:
            mComposite.execute(compute);
            break;
        case PassId::SsaoRaw:
            mSsaoRaw.execute(compute);
            break;
        case PassId::Ssao:
            mSsao.execute(compute);
            break;
        case PassId::PostGrade:
            mGrade.execute(compute);
            break;
        case PassId::Final:
            mFinal.execute(compute);
            break;
    }
}

void Pipeline::execute(const FrameContext& f) {
    const bool skyOn = f.skyOcclusion.params.w > 0.5f;
    const PassSet passes = passesFor(f.wanted, unreadWith(skyOn));
    resize(f);
    gpu::FrameUniforms u = f.setup.uniforms;
    u.ssaoStrength = skyOn ? 0.0f : 1.0f;  // the ambient's occlusion comes from one of the two
    u.tilesX = mLightCull.tilesX();
    u.tilesY = mLightCull.tilesY();
    u.material.x = f.scene.hasEmissiveOrOcclusion() ? 1.0f : 0.0f;
    mFrameUbo.upload(&u, sizeof(u));
    gl::bindUniformBlock(gpu::kUboFrame, mFrameUbo);
    mSkyUbo.upload(&f.skyOcclusion, sizeof(f.skyOcclusion));
    gl::bindUniformBlock(gpu::kUboSkyOcclusion, mSkyUbo);

    // Levels of detail: triangles near the target area in pixels, for the camera and the map.
    const std::vector<int> cameraLevels = f.scene.lodLevels(f.setup.cameraLod, f.setup.lodPixels);
    const std::vector<int> lightLevels = f.scene.lodLevels(f.setup.lightLod, f.setup.lodPixels);
    mTrianglesDrawn = 0;
    if (passes[static_cast<std::size_t>(PassId::GBuffer)])
        for (const auto& r : f.scene.ranges(cameraLevels)) mTrianglesDrawn += r.count;
    mMomentsReused = false;
    // Barriers only where a pass depends on an earlier one (BarrierTracker): passes that need
    // nothing of each other's (shadow and sky occlusion; diffuse, specular, reflection and the
    // light cull) run without the GPU draining between them.
    BarrierTracker barriers;
    const auto objectOf = [&](Resource r) { return object(r, f); };
    for (const PassInfo& p : kPasses) {
        if (!passes[static_cast<std::size_t>(p.id)]) continue;
        // The sky maps depend on the scene and the directions only; off, nothing reads them.
        const bool skyMaps = p.id == PassId::SkyVisibility;
        SkyMapsKey skyKey;
        if (skyMaps) {
            if (!skyOn) continue;
            skyKey = {f.scene.generation(), int(f.skyOcclusion.params.x), f.skyOcclusionSize,
                      f.skyOcclusion.centreRadius};
            if (skyKey == mSkyMapsKey) continue;
        }
        // At scale 1 or off, the traced sky occlusion is the sky occlusion (texture()).
        if (p.id == PassId::SkyOcclusionUp && !skyUpsampled(f)) continue;
        // The shadow moments depend on the scene, the light and the map size, not the camera.
        const bool moments = p.id == PassId::ShadowMoments;
        MomentsKey key;
        if (moments) {
            key = momentsKey(f, lightLevels);
            if (mCacheMoments && key == mMomentsKey) {
                mMomentsReused = true;
                continue;
            }
        }
        if (barriers.needed(p, objectOf)) {
            gl::computeBarrier();
            barriers.barrier();
        }
        bindReads(p.reads, f);
        f.timer.begin(std::string(p.name));
        run(p.id, f, cameraLevels, lightLevels);
        f.timer.end();
        barriers.ran(p, passWrites(p.id, f.computePasses, f.computeRaster), objectOf);
        // Recorded only once drawn: a frame that failed mid-pass leaves the next one to redraw.
        if (moments) mMomentsKey = std::move(key);
        if (skyMaps) mSkyMapsKey = skyKey;
    }
    if (barriers.pending()) gl::computeBarrier();  // for the views, the encoder and readback
}

const gl::Texture& Pipeline::stageBuffer(Stage s) const {
    switch (s) {
        case Stage::Depth:
            return mGBuffer.depth();
        case Stage::Normals:
            return mGBuffer.normals();
        case Stage::ShadowMoments:
            return mMoments.moments();
        case Stage::Shadow:
            return mShadow.output();
        case Stage::Diffuse:
            return mDiffuse.output();
        case Stage::Specular:
            return mSpecular.output();
        case Stage::Reflection:
            return mReflection.output();
        case Stage::Composite:
            return mComposite.output();
        case Stage::Ssao:
            return mSsao.output();
        case Stage::Final:
            return mFinal.output();
    }
    return mFinal.output();
}

const gl::Texture& Pipeline::displayView(Stage s, bool compute, gl::GpuTimer& timer) {
    if (s == Stage::Final) return mFinal.output();
    int mode = gpu::kViewHdr;
    switch (s) {
        case Stage::Depth:
            mode = gpu::kViewLinearDepth;
            break;
        case Stage::Normals:
            mode = gpu::kViewNormals;
            break;
        case Stage::ShadowMoments:
            mode = gpu::kViewMomentsMean;
            break;
        case Stage::Shadow:
        case Stage::Ssao:
            mode = gpu::kViewScalar;
            break;
        default:
            break;
    }
    // The view reads the stage at its generic input and the depth (to tell sky from surface).
    gl::bindTexture(textureUnit(Resource::Depth), mGBuffer.depth());
    gl::bindTexture(gpu::kTexInput, stageBuffer(s));
    timer.begin("view");
    mView.setInt("uMode", mode);
    mView.execute(compute);
    if (compute) gl::computeBarrier();  // its image stores, before readback or the encoder
    timer.end();
    return mView.output();
}

}  // namespace bodhi::render
