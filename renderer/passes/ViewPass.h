#pragma once
// The 8-bit, top-down display view of a stage that is not the final image (view.glsl): linear
// depth, normals as colours, the moments' mean depth, a scalar as grey, or HDR colour exposed
// and tone-mapped. Reads the stage's buffer at the generic input and the depth (sky or surface).
#include "renderer/passes/ScreenPass.h"

namespace bodhi::render {

class ViewPass final : public ScreenPass {
public:
    explicit ViewPass(const PassInfo& row) : ScreenPass(row) {}
    /// ctx.request: the stage, whose buffer is bound as what it is shown.
    void record(const PassContext& ctx) override;
};

}  // namespace bodhi::render
