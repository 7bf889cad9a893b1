#include "renderer/passes/TemporalPass.h"

#include <cmath>

#include "renderer/gpu/Shared.h"

namespace bodhi::render {

namespace {
// A camera that moves farther than this share of its distance to the target in one frame, or
// turns more than this angle, has cut: its history belongs to another view.
constexpr float kCutMove = 0.5f;
constexpr float kCutCosAngle = 0.7071f;  // 45 degrees

gl::Texture historyTexture(GLenum format, int w, int h, const char* name) {
    gl::Texture t = gl::Texture::create2D(format, w, h);
    t.setFilter(GL_LINEAR, GL_LINEAR);
    t.setWrap(GL_CLAMP_TO_EDGE);
    gl::label(t, name);
    return t;
}
}  // namespace

std::uint64_t TemporalHistory::bytes() const {
    std::uint64_t n = 0;
    for (int i = 0; i < 2; ++i) {
        if (color[i]) n += std::uint64_t(color[i].width()) * color[i].height() * 8;
        if (depth[i]) n += std::uint64_t(depth[i].width()) * depth[i].height() * 2;
    }
    return n;
}

TemporalPass::TemporalPass()
    : mProgram(gl::Program::compute("temporal.comp")),
      mUbo(gl::Buffer::create(sizeof(gpu::TemporalUniforms))) {}

void TemporalPass::resize(const PassContext& ctx) {
    mHistory = ctx.frame.history;
    if (!mHistory) throw gl::GlError("a temporal frame needs a history");
    TemporalHistory& h = *mHistory;
    if (h.written) {
        h.read = 1 - h.read;
        h.written = false;
    }
    const int w = ctx.outputWidth, hgt = ctx.outputHeight;
    if (!h.color[0] || h.color[0].width() != w || h.color[0].height() != hgt) {
        for (int i = 0; i < 2; ++i) {
            h.color[i] = historyTexture(GL_RGBA16F, w, hgt, "history");
            h.depth[i] = historyTexture(GL_R16F, w, hgt, "history_depth");
        }
        h.valid = false;
    }
    const FrameSetup& s = ctx.frame.setup;
    const glm::vec3 eye(s.uniforms.eyePos);
    const glm::vec3 target(s.camera.target[0], s.camera.target[1], s.camera.target[2]);
    const glm::vec3 forward = glm::normalize(target - eye);
    const float reach = glm::length(target - eye);
    const bool cut = glm::length(eye - h.prevEye) > kCutMove * reach ||
                     glm::dot(forward, h.prevForward) < kCutCosAngle;
    if (ctx.frame.historyReset || ctx.frame.historyKey != h.key || cut) h.valid = false;
    mLightingChanged = h.valid && ctx.frame.lighting != h.lighting;
}

void TemporalPass::record(const PassContext& ctx) {
    const TemporalHistory& h = *mHistory;
    const FrameSetup& s = ctx.frame.setup;
    gpu::TemporalUniforms t{};
    t.viewProj = s.viewProjUnjittered;
    t.prevViewProj = h.prevViewProj;
    t.jitter = {s.jitter.x, s.jitter.y, h.valid ? 1.0f : 0.0f, 0.0f};
    t.size = {float(ctx.outputWidth), float(ctx.outputHeight), float(ctx.width), float(ctx.height)};
    t.params = {kMaxSamples, kMaxSamplesLightChanged, mLightingChanged ? 1.0f : 0.0f, 0.0f};
    t.motion = {kMaxSamplesMoving, kMovingPixels, kReconstructionSharpness,
                kReconstructionSharpnessAlone};
    t.clip = {kClipSigmaAtRest, kClipSigmaMoving, 0.0f, 0.0f};
    mUbo.upload(&t, sizeof t);
    gl::bindUniformBlock(gpu::kUboTemporal, mUbo);
    const int write = 1 - h.read;
    gl::bindImage(gpu::kImgOut, h.color[write], GL_WRITE_ONLY);
    gl::bindImage(gpu::kImgOutDepth, h.depth[write], GL_WRITE_ONLY);
    gl::dispatchUnordered(mProgram, (ctx.outputWidth + gpu::kGroupSize - 1) / gpu::kGroupSize,
                          (ctx.outputHeight + gpu::kGroupSize - 1) / gpu::kGroupSize);
}

void TemporalPass::recorded(const PassContext& ctx) {
    TemporalHistory& h = *mHistory;
    const FrameSetup& s = ctx.frame.setup;
    h.written = true;
    h.valid = true;
    ++h.frames;
    h.prevViewProj = s.viewProjUnjittered;
    h.prevEye = glm::vec3(s.uniforms.eyePos);
    const glm::vec3 target(s.camera.target[0], s.camera.target[1], s.camera.target[2]);
    h.prevForward = glm::normalize(target - h.prevEye);
    h.key = ctx.frame.historyKey;
    h.lighting = ctx.frame.lighting;
}

const gl::Texture* TemporalPass::target(Resource r) const {
    if (!mHistory) return nullptr;
    const TemporalHistory& h = *mHistory;
    // Until the next frame's resize swaps them, `read` is last frame's and 1 - read this one's.
    switch (r) {
        case Resource::History:
            return &h.color[h.read];
        case Resource::HistoryDepth:
            return &h.depth[h.read];
        case Resource::Resolved:
            return &h.color[1 - h.read];
        case Resource::ResolvedDepth:
            return &h.depth[1 - h.read];
        default:
            return nullptr;
    }
}

}  // namespace bodhi::render
