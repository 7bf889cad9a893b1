#include "renderer/passes/ViewPass.h"

#include "renderer/gpu/Shared.h"

namespace bodhi::render {
using core::Stage;

namespace {
int viewMode(Stage s) {
    switch (s) {
        case Stage::Depth:
            return gpu::kViewLinearDepth;
        case Stage::Normals:
            return gpu::kViewNormals;
        case Stage::ShadowMoments:
            return gpu::kViewMomentsMean;
        case Stage::Shadow:
        case Stage::Ssao:
            return gpu::kViewScalar;
        default:
            return gpu::kViewHdr;
    }
}
}  // namespace

void ViewPass::record(const PassContext& ctx) {
    setInt("uMode", viewMode(ctx.request->stage));
    ScreenPass::record(ctx);
}

}  // namespace bodhi::render
