#include "renderer/passes/LightCullPass.h"

namespace bodhi::render {

LightCullPass::LightCullPass() : mProgram(gl::Program::compute("light_cull.comp")) {}

void LightCullPass::resize(int width, int height) {
    const int tx = tiles(width), ty = tiles(height);
    if (tx == mTilesX && ty == mTilesY && mTiles) return;
    mTilesX = tx;
    mTilesY = ty;
    mTiles =
        gl::Buffer::create(std::size_t(tx) * ty * (gpu::kMaxLightsPerTile + 1) * 4, nullptr, 0);
}

void LightCullPass::upload(const std::vector<gpu::PointLight>& lights) {
    std::size_t bytes = std::max<std::size_t>(lights.size(), 1) * sizeof(gpu::PointLight);
    if (!mLights || mLights.size() < bytes) mLights = gl::Buffer::create(bytes);
    if (!lights.empty()) mLights.upload(lights.data(), lights.size() * sizeof(gpu::PointLight));
}

void LightCullPass::bindBuffers() const {
    gl::bindStorage(gpu::kSsboLights, mLights);
    gl::bindStorage(gpu::kSsboTiles, mTiles);
}

void LightCullPass::record(const PassContext& ctx) {
    upload(ctx.frame.setup.lights);
    execute();
}

void LightCullPass::execute() {
    bindBuffers();
    gl::dispatch(mProgram, mTilesX, mTilesY);
}

}  // namespace bodhi::render
