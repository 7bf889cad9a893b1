#include "renderer/Pipeline.h"

namespace bodhi::render {
using protocol::Stage;

namespace {
constexpr std::size_t idx(Stage s) {
    return static_cast<std::size_t>(s);
}
}  // namespace

StageSet withDependencies(StageSet w) {
    // Walk from the last stage back: each stage adds what it reads.
    if (w[idx(Stage::Final)]) w.set(idx(Stage::Composite)).set(idx(Stage::Ssao));
    if (w[idx(Stage::Composite)])
        w.set(idx(Stage::Diffuse))
            .set(idx(Stage::Specular))
            .set(idx(Stage::Reflection))
            .set(idx(Stage::Shadow));
    if (w[idx(Stage::Specular)]) w.set(idx(Stage::Shadow));
    if (w[idx(Stage::Shadow)]) w.set(idx(Stage::ShadowMoments));
    if ((w & ~StageSet().set(idx(Stage::ShadowMoments))).any())
        w.set(idx(Stage::Depth)).set(idx(Stage::Normals));
    return w;
}

Pipeline::Pipeline()
    : mFrameUbo(gl::Buffer::create(sizeof(gpu::FrameUniforms))),
      mShadow("shadow", "shadow.glsl", GL_RGBA16F),
      mDiffuse("diffuse", "diffuse.glsl", GL_RGBA16F),
      mSpecular("specular", "specular.glsl", GL_RGBA16F),
      mReflection("reflection", "reflection.glsl", GL_RGBA16F),
      mComposite("composite", "composite.glsl", GL_RGBA16F),
      mSsaoRaw("ssao", "ssao.glsl", GL_RGBA16F),
      mSsao("ssao_blur", "ssao_blur.glsl", GL_RGBA16F),
      mGrade("post_grade", "post_grade.glsl", GL_RGBA16F),
      mFinal("final", "post_edge.glsl", GL_RGBA8, true),
      mView("view", "view.glsl", GL_RGBA8, true) {
    auto noise = ssaoNoise();
    mNoise = gl::Texture::create2D(GL_RG16F, gpu::kNoiseSize, gpu::kNoiseSize);
    mNoise.setFilter(GL_NEAREST, GL_NEAREST);
    glTextureSubImage2D(mNoise.get(), 0, 0, 0, gpu::kNoiseSize, gpu::kNoiseSize, GL_RG, GL_FLOAT,
                        noise.data());
}

void Pipeline::bindInputs(const gl::Texture& skyCube) {
    glBindBufferBase(GL_UNIFORM_BUFFER, gpu::kUboFrame, mFrameUbo.get());
    glBindTextureUnit(gpu::kTexDepth, mGBuffer.depth().get());
    glBindTextureUnit(gpu::kTexNormals, mGBuffer.normals().get());
    glBindTextureUnit(gpu::kTexAlbedo, mGBuffer.albedo().get());
    glBindTextureUnit(gpu::kTexShadowMoments, mMoments.moments().get());
    glBindTextureUnit(gpu::kTexShadow, mShadow.output().get());
    glBindTextureUnit(gpu::kTexSky, skyCube.get());
    glBindTextureUnit(gpu::kTexSsao, mSsao.output().get());
    glBindTextureUnit(gpu::kTexDiffuse, mDiffuse.output().get());
    glBindTextureUnit(gpu::kTexSpecular, mSpecular.output().get());
    glBindTextureUnit(gpu::kTexReflection, mReflection.output().get());
    glBindTextureUnit(gpu::kTexComposite, mComposite.output().get());
    glBindTextureUnit(gpu::kTexNoise, mNoise.get());
}

void Pipeline::execute(const FrameSetup& setup, const SceneGpu& scene, const gl::Texture& skyCube,
                       int width, int height, int shadowMapSize, bool compute, bool computeRaster,
                       StageSet wanted, gl::GpuTimer& timer) {
    StageSet need = withDependencies(wanted);
    mGBuffer.resize(width, height);
    mMoments.resize(shadowMapSize);
    mLightCull.resize(width, height);
    for (ScreenPass* p : {&mShadow, &mDiffuse, &mSpecular, &mReflection, &mComposite, &mSsaoRaw,
                          &mSsao, &mGrade, &mFinal, &mView})
        p->resize(width, height);
    gpu::FrameUniforms u = setup.uniforms;
    u.lightInfo.y = mLightCull.tilesX();
    u.lightInfo.z = mLightCull.tilesY();
    mFrameUbo.upload(&u, sizeof(u));
    bindInputs(skyCube);

    auto run = [&](const char* name, auto&& fn) {
        timer.begin(name);
        fn();
        timer.end();
    };
    // Levels of detail: triangles near the target area in pixels, for the camera and the map.
    const std::vector<int> cameraLevels = scene.lodLevels(setup.cameraLod, setup.lodPixels);
    const std::vector<int> lightLevels = scene.lodLevels(setup.lightLod, setup.lodPixels);
    mTrianglesDrawn = 0;
    for (const auto& r : scene.ranges(cameraLevels)) mTrianglesDrawn += r.count;
    if (need[idx(Stage::Depth)]) {
        run("gbuffer", [&] {
            if (computeRaster)
                mGBuffer.executeCompute(scene, cameraLevels, setup.uniforms.viewProj, mRaster);
            else
                mGBuffer.execute(scene, cameraLevels);
        });
        // The depth target differs between the paths: later passes read the one just written.
        glBindTextureUnit(gpu::kTexDepth, mGBuffer.depth().get());
    }
    mMomentsReused = false;
    if (need[idx(Stage::ShadowMoments)]) {
        MomentsKey key{scene.generation(), shadowMapSize, setup.uniforms.lightViewProj,
                       computeRaster, lightLevels};
        if (mCacheMoments && key == mMomentsKey) {
            mMomentsReused = true;
        } else {
            run("shadow_moments", [&] {
                if (computeRaster)
                    mMoments.executeCompute(scene, lightLevels, setup.uniforms.lightViewProj,
                                            setup.shadowDepthMap, mRaster);
                else
                    mMoments.execute(scene, lightLevels);
            });
            mMomentsKey = key;
        }
    }
    if (need[idx(Stage::Shadow)]) run("shadow", [&] { mShadow.execute(compute); });
    if (need[idx(Stage::Diffuse)]) run("diffuse", [&] { mDiffuse.execute(compute); });
    if (need[idx(Stage::Specular)]) run("specular", [&] { mSpecular.execute(compute); });
    if (need[idx(Stage::Reflection)]) run("reflection", [&] { mReflection.execute(compute); });
    if (need[idx(Stage::Composite)]) {
        mLightCull.upload(setup.lights);
        run("light_cull", [&] { mLightCull.execute(); });
        mLightCull.bindBuffers();
        run("composite", [&] { mComposite.execute(compute); });
    }
    if (need[idx(Stage::Ssao)]) {
        run("ssao", [&] { mSsaoRaw.execute(compute); });
        glBindTextureUnit(gpu::kTexInput, mSsaoRaw.output().get());
        run("ssao_blur", [&] { mSsao.execute(compute); });
    }
    if (need[idx(Stage::Final)]) {
        run("post_grade", [&] { mGrade.execute(compute); });
        glBindTextureUnit(gpu::kTexInput, mGrade.output().get());
        run("final", [&] { mFinal.execute(compute); });
    }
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
    glBindTextureUnit(gpu::kTexInput, stageBuffer(s).get());
    timer.begin("view");
    mView.setInt("uMode", mode);
    mView.execute(compute);
    timer.end();
    return mView.output();
}

}  // namespace bodhi::render
