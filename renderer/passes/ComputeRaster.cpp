#include "renderer/passes/ComputeRaster.h"

#include <algorithm>
#include <cstdio>

#include "renderer/gpu/Shared.h"

namespace bodhi::render {
namespace {

constexpr const char* kInt64 =
    "#extension GL_ARB_gpu_shader_int64 : require\n"
    "#extension GL_NV_shader_atomic_int64 : require\n"
    "#define BODHI_ATOMIC64\n";
constexpr const char* kDepthOnly = "#define BODHI_DEPTH_ONLY\n";

std::string rasterDefines(bool small, const char* variant) {
    return std::string(variant) +
           (small ? "#define BODHI_RASTER_SMALL\n" : "#define BODHI_RASTER_BIG\n");
}

gl::Program rasterProgram(bool small, const char* variant) {
    return gl::Program::compute("vis_raster.comp", rasterDefines(small, variant));
}

int groups(std::size_t n, int size) {
    return static_cast<int>((n + std::size_t(size) - 1) / std::size_t(size));
}

}  // namespace

ComputeRaster::ComputeRaster(bool allow64)
    : mClear(gl::Program::compute("vis_clear.comp")),
      mUbo(gl::Buffer::create(sizeof(gpu::RasterUniforms))) {
    mAtomic64 = allow64 && gl::hasExtension("GL_NV_shader_atomic_int64") &&
                gl::hasExtension("GL_ARB_gpu_shader_int64");
    if (mAtomic64) {
        try {
            mVis64 = {rasterProgram(true, kInt64), rasterProgram(false, kInt64)};
        } catch (const gl::GlError& e) {
            // A driver that lists the extensions but cannot build the shader keeps the portable
            // path.
            std::fprintf(stderr, "bodhi: 64-bit atomic raster unavailable, using two passes: %s\n",
                         e.what());
            mAtomic64 = false;
        }
    }
    if (!mAtomic64) mVis32 = {rasterProgram(true, ""), rasterProgram(false, "")};
    mDepth = {rasterProgram(true, kDepthOnly), rasterProgram(false, kDepthOnly)};
}

std::string ComputeRaster::atomic64Source(bool small) {
    return gl::assembleShader("vis_raster.comp", rasterDefines(small, kInt64));
}

std::size_t ComputeRaster::bytesFor(Target target, int width, int height) {
    std::size_t n = std::size_t(width) * std::size_t(height);
    n = target == Target::Visibility ? n * 8 : n * 4;
    return (n + 15) / 16 * 16;  // the clear writes uvec4s
}

void ComputeRaster::batch(Variant& v, const std::vector<const TriangleRange*>& ranges, bool cull,
                          gpu::RasterUniforms& u) {
    if (ranges.empty()) return;
    // Resets the big-triangle list (no pixels: uCount 0), so each batch covers its own.
    mClear.setUint("uCount", 0);
    gl::dispatch(mClear, 1);
    u.target.w = cull ? 1 : 0;
    for (const TriangleRange* range : ranges) {
        if (range->count == 0) continue;
        u.target.z = static_cast<int>(range->count);
        u.mode.y = static_cast<int>(range->first);
        mUbo.upload(&u, sizeof(u));
        gl::dispatch(v.small, groups(range->count, gpu::kRasterGroup));
    }
    gl::dispatchIndirect(v.big, mBigTris);  // header: (listed triangles, kRasterSlices, 1)
}

void ComputeRaster::run(Variant& v, const SceneGpu& scene, const std::vector<TriangleRange>& ranges,
                        bool cullSingleSided, gpu::RasterUniforms& u) {
    // Opaque ranges in (at most) two batches, culled or not, as the big pass reads one cull
    // flag; each alpha-tested range alone, with its material bound for the cut-out.
    std::vector<const TriangleRange*> culled, unculled;
    for (const auto& range : ranges)
        if (!range.alphaTested)
            (cullSingleSided && range.singleSided ? culled : unculled).push_back(&range);
    u.mode.z = 0;
    batch(v, unculled, false, u);
    batch(v, culled, true, u);
    u.mode.z = 1;
    for (const auto& range : ranges) {
        if (!range.alphaTested || range.count == 0) continue;
        scene.bindMaterial(range.material);
        batch(v, {&range}, cullSingleSided && range.singleSided, u);
    }
    u.mode.z = 0;
}

void ComputeRaster::rasterize(const SceneGpu& scene, const std::vector<TriangleRange>& ranges,
                              const glm::mat4& viewProj, int width, int height, Target target,
                              glm::vec2 depthMap, bool cullSingleSided, gl::Buffer& buffer) {
    const std::size_t bytes = bytesFor(target, width, height);
    if (buffer.size() < bytes) buffer = gl::Buffer::create(bytes, nullptr, 0);
    std::size_t listed = 0;
    for (const auto& range : ranges) listed += range.count;
    const std::size_t listBytes = 16 + 4 * std::max<std::size_t>(listed, 1);
    if (mBigTris.size() < listBytes) mBigTris = gl::Buffer::create(listBytes, nullptr, 0);

    gpu::RasterUniforms u{};
    u.viewProj = viewProj;
    u.invViewProj = glm::inverse(viewProj);
    u.target = {width, height, 0, 0};
    u.depthMap = {depthMap.x, depthMap.y, 0, 0};
    gl::bindUniformBlock(gpu::kUboRaster, mUbo);
    gl::bindStorage(gpu::kSsboVis, buffer);
    gl::bindStorage(gpu::kSsboBigTris, mBigTris);
    gl::bindStorage(gpu::kSsboVertices, scene.vertexBuffer());
    gl::bindStorage(gpu::kSsboIndices, scene.indexBuffer());
    gl::bindStorage(gpu::kSsboColors, scene.colorBuffer());

    mClear.setUint("uCount", static_cast<GLuint>(bytes / 16));
    gl::dispatch(mClear, groups(bytes / 16, 256));

    auto pass = [&](int mode, Variant& v) {
        u.mode = {mode, 0, 0, 0};
        run(v, scene, ranges, cullSingleSided, u);
    };
    if (target == Target::Depth) {
        pass(gpu::kRasterDepthOnly, mDepth);
    } else if (mAtomic64) {
        pass(gpu::kRasterVis64, mVis64);
    } else {
        pass(gpu::kRasterVisDepth, mVis32);
        pass(gpu::kRasterVisId, mVis32);
    }
}

}  // namespace bodhi::render
