#pragma once
// Tiled light culling (compute): per 16x16 tile, the point lights whose spheres reach the tile's
// depth range, so composite's cost follows the lights that matter, not the light count.
#include <vector>

#include "renderer/PassContext.h"
#include "renderer/gl/Gl.h"
#include "renderer/gpu/Shared.h"

namespace bodhi::render {

class LightCullPass final : public RecordedPass {
public:
    LightCullPass();
    /// Tiles across `pixels` (the frame block's tilesX/tilesY).
    static int tiles(int pixels) { return (pixels + gpu::kTileSize - 1) / gpu::kTileSize; }
    void resize(const PassContext& ctx) override { resize(ctx.width, ctx.height); }
    /// Uploads the frame's point lights and culls them per tile.
    void record(const PassContext& ctx) override;
    void bindBuffers(Resource) const override { bindBuffers(); }
    void resize(int width, int height);
    void upload(const std::vector<gpu::PointLight>& lights);
    void execute();
    int tilesX() const { return mTilesX; }
    int tilesY() const { return mTilesY; }
    /// Binds the light and tile buffers for passes that read them.
    void bindBuffers() const;

private:
    gl::Program mProgram;
    gl::Buffer mLights{}, mTiles{};
    int mTilesX = 0, mTilesY = 0;
};

}  // namespace bodhi::render
