#pragma once
// What a frame will cost this device, in milliseconds, predicted from its FrameDesc before it
// is queued (the --max-render-ms budget, the order of the render queue) and learnt from the
// frames the renderer measured.
//
// Every timed pass (FrameImage::passes), the render thread's readback and every CPU encoder has
// a row: the work it does for a desc in its own unit (pixels shaded, shadow texels, sky
// directions x texels, pixels x lights, ...) and a prior of fixed plus per-unit milliseconds
// measured on llvmpipe (2 cores, the slowest device the server runs on), so a server that has
// measured nothing yet over-predicts rather than under. Each measured pass gives a ratio of its
// time to the prior's; a row's scale is the median of its last kSamples ratios (one slow frame
// moves nothing), and a row measured not even once keeps its prior (kMinSamples: the renderer's
// warm-up frame is one measurement, after which a fast GPU's first large frame is predicted
// from it, not from llvmpipe's priors, which would refuse it). A pass the table
// does not know is learnt per shaded pixel under its own name, from its first measurement on.
//
// Passes that the renderer skips when their inputs did not change (the shadow moments and the
// sky's depth maps) are counted unless the desc's key for them (scene, map size, light, ...)
// equals that of the last frame observed, which left them in the renderer.
#include <array>
#include <cstddef>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "core/FrameDesc.h"
#include "core/FrameImage.h"

namespace bodhi::server {

struct CostPrediction {
    double renderMs = 0.0;  ///< the render thread: every pass and the readback
    double encodeMs = 0.0;  ///< the encode pool: every stage's CPU encoder
    double totalMs() const { return renderMs + encodeMs; }
    std::string dearest;  ///< the row that costs most, e.g. "composite 410 ms"
};

class RenderCostModel {
public:
    static constexpr std::size_t kSamples = 15;
    static constexpr std::size_t kMinSamples = 1;

    /// Thread-safe. `desc` has quality=auto applied (or is not auto).
    CostPrediction predict(const core::FrameDesc& desc) const;
    /// A frame the renderer finished for `desc` (render thread): its passes and readback.
    void observe(const core::FrameDesc& desc, const core::FrameImage& image);
    /// One stage of `pixels` encoded by `encoder` in `ms` (encode threads).
    void observeEncode(core::Encoder encoder, double pixels, double ms);

    /// The row's learnt scale over its prior (1 before any measurement), for tests and /metrics.
    double scale(std::string_view row) const;

private:
    struct Row {
        std::array<double, kSamples> ratios{};
        std::size_t count = 0;  ///< ratios seen, all time
        double scale() const;
        void add(double ratio);
    };
    double predictLocked(const core::FrameDesc& desc, std::string& dearest,
                         double& encodeMs) const;

    mutable std::mutex mMutex;
    std::map<std::string, Row, std::less<>> mRows;
    std::string mLastMoments, mLastSkyMaps;  ///< keys of the last frame observed
};

}  // namespace bodhi::server
