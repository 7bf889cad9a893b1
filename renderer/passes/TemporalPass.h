#pragma once
// Temporal accumulation (temporal.comp): resolves the jittered graded frame against a session's
// history. Reads: depth, the graded frame (render size), the history's colour and depth (asked
// size). Writes: the resolved colour (rgb graded, a: samples accumulated) and each pixel's linear
// view depth, at the asked size; they are the next frame's history.
//
// Each pixel is reprojected into the previous frame from the closest depth of its 3x3 and both
// frames' unjittered view-projections (the scene is static: the camera and the light move). The
// history is dropped where it cannot hold: no history yet, a reset (a cut, a new size, scene, sky
// or render scale, or a camera jump), off screen in the previous frame, or disoccluded (its depth
// there differs from what this surface's was). What is left is clipped to the box of the current
// 3x3's YCoCg mean +- a few standard deviations (Salvi's variance clip), so a change of lighting
// or a surface the depth test missed pulls it to the current frame, and blended as a running
// mean of up to kMaxSamples samples (fewer in a frame whose lighting changed). The history is
// read through a Catmull-Rom filter so repeated resampling does not blur it.
#include <chrono>
#include <cstdint>
#include <string>

#include "renderer/PassContext.h"

namespace bodhi::render {

/// A session's history: the resolved frame it read and the one it writes, swapped per frame.
struct TemporalHistory {
    gl::Texture color[2]{}, depth[2]{};
    int read = 0;                  ///< the index last frame wrote (this frame reads)
    bool written = false;          ///< a frame resolved into 1 - read since the last swap
    bool valid = false;            ///< `read` holds a resolved frame this frame may use
    std::uint64_t frames = 0;      ///< frames resolved into it: the jitter sequence's index
    glm::mat4 prevViewProj{1.0f};  ///< unjittered, of the frame `read` was resolved for
    glm::vec3 prevEye{0.0f}, prevForward{0.0f};
    /// What a frame must share with the last to use its history, and what its lighting was.
    std::string key;
    std::string lighting;
    std::chrono::steady_clock::time_point lastUse{};

    std::uint64_t bytes() const;
};

class TemporalPass final : public RecordedPass {
public:
    TemporalPass();
    /// Most samples a pixel's history counts (a running mean of as many frames), and the most in
    /// a frame whose lighting changed (the sun, the point lights, the exposure or the sky).
    static constexpr float kMaxSamples = 16.0f;
    static constexpr float kMaxSamplesLightChanged = 2.0f;
    /// Most samples a pixel moving kMovingPixels output pixels a frame or more keeps (between
    /// rest and that speed, fewer the faster): each frame resamples its history, which blurs it
    /// a little more, and a history many frames deep is resampled as many times. Measured
    /// against the path-traced truth (docs/accuracy.md), half a sample from half a pixel a frame
    /// beats both a deeper moving history and none.
    static constexpr float kMaxSamplesMoving = 0.5f;
    static constexpr float kMovingPixels = 0.5f;
    /// The current frame's reconstruction of a pixel weighs each render sample by
    /// exp(-k d^2), d its distance in output pixels. Into a history, k = 6 (a Gaussian of 0.29
    /// pixels' standard deviation, the spread of a pixel's own box): what the accumulated mean
    /// converges to is as sharp as the pixel, where the Blackman-Harris fit (k = 2.29) blurs it
    /// by about a pixel. Without history that fit is used (mixed towards the sharp one up to half
    /// a sample of history): one jittered sample alone sits up to half a pixel off the pixel's
    /// centre, and its neighbours' weight puts it back.
    static constexpr float kReconstructionSharpness = 6.0f;
    static constexpr float kReconstructionSharpnessAlone = 2.29f;
    /// The clip box's half-width in standard deviations of the current 3x3, for a pixel moving
    /// kMovingPixels a frame or more and at rest (between them, narrower the faster). At rest
    /// the 3x3 of one jittered frame spreads less than the fine detail its history converged to
    /// (the ground's relief), and a narrow box clips that history back towards one frame; the
    /// wider box at rest was measured against the path-traced truth (docs/accuracy.md).
    static constexpr float kClipSigmaMoving = 1.25f;
    static constexpr float kClipSigmaAtRest = 2.5f;
    /// Swaps in last frame's resolve, sizes the targets and decides whether the history holds.
    void resize(const PassContext& ctx) override;
    void record(const PassContext& ctx) override;
    void recorded(const PassContext& ctx) override;
    const gl::Texture* target(Resource r) const override;

private:
    gl::Program mProgram;
    gl::Buffer mUbo;
    TemporalHistory* mHistory = nullptr;  ///< this frame's (FrameContext::history)
    bool mLightingChanged = false;
};

}  // namespace bodhi::render
