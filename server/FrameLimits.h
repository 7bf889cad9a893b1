#pragma once
// What the server adds to core::validate() before it accepts a desc, REST render and session
// alike: image size against this server and renderer (413), scene and sky names the renderer
// knows (404, 422 for a refused scene file), quality=auto's table (400 no entry, 503 none loaded)
// and the predicted cost against --max-render-ms (413). quality=auto is applied here, once, when
// the desc is accepted: the ETag and cache key of a REST render and the cost check follow the
// knobs the table chose, and a session renders the desc admitted with its last patch.
#include "core/AutoQualityTable.h"
#include "core/FrameDesc.h"
#include "core/FrameRenderer.h"
#include "server/RenderCost.h"
#include "server/ServerConfig.h"

namespace bodhi::server {

struct FrameLimits {
    const ServerConfig& config;
    const core::RendererInfo& renderer;
    const core::AutoQualityTable& autoQuality;
    const RenderCostModel& cost;

    /// The desc as it renders (quality=auto applied; idempotent), or throws ApiError.
    core::FrameDesc admit(const core::FrameDesc& desc) const;

private:
    void checkSize(const core::FrameDesc& d) const;
    void checkNames(const core::FrameDesc& d) const;
    void checkCost(const core::FrameDesc& applied) const;
};

}  // namespace bodhi::server
