// Temporal accumulation (renderer/passes/TemporalPass.h, docs/accuracy.md "Temporal
// accumulation"): where it helps, and where the method is known to fail, each measured against
// the same view rendered without history and supersampled 4x4 (the truth here: the path-traced
// truth is the GPU benchmark's). Errors are mean |luminance| differences of the 8-bit frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "renderer/Renderer.h"
#include "renderer/gl/Gl.h"
#include "renderer/gpu/Shared.h"

using namespace bodhi;

namespace {

constexpr int kW = 128, kH = 72;

render::Renderer& renderer() {
    static render::Renderer* r = [] {
        render::RendererOptions o;
        o.log = false;
        return new render::Renderer(o);
    }();
    return *r;
}

// The default scene orbited: `deg` around the model from the default camera.
core::FrameDesc orbitDesc(float deg) {
    core::FrameDesc d;
    d.width = kW;
    d.height = kH;
    d.format = core::ImageFormat::Png;
    d.quality.shadowMapSize = 1024;  // llvmpipe: keep the test fast; the method is the same
    d.quality.skyOcclusionDirections = 16;
    core::Camera cam;
    const glm::vec3 target(cam.target[0], cam.target[1], cam.target[2]);
    const glm::vec3 eye(cam.eye[0], cam.eye[1], cam.eye[2]);
    const glm::mat4 rot = glm::rotate(glm::mat4(1.0f), glm::radians(deg), glm::vec3(0, 1, 0));
    const glm::vec3 e = target + glm::vec3(rot * glm::vec4(eye - target, 0.0f));
    cam.eye = {e.x, e.y, e.z};
    d.camera = cam;
    return d;
}

core::FrameDesc temporalDesc(float deg, std::uint64_t history) {
    core::FrameDesc d = orbitDesc(deg);
    d.quality.temporal = core::Temporal::Taa;
    d.historyId = history;
    return d;
}

std::vector<float> luminance(const core::FrameImage& f) {
    EXPECT_TRUE(f.ok()) << f.error;
    const core::StageImage& s = f.stages.at(0);
    const std::uint8_t* p = s.pixels().data();
    std::vector<float> out(std::size_t(s.width) * s.height);
    for (std::size_t i = 0; i < out.size(); ++i)
        out[i] = (0.2126f * p[4 * i] + 0.7152f * p[4 * i + 1] + 0.0722f * p[4 * i + 2]) / 255.0f;
    return out;
}

// The view without history, supersampled 4x4.
std::vector<float> truth(core::FrameDesc d) {
    d.quality.temporal = core::Temporal::Off;
    d.quality.renderScale = 1.0f;
    d.historyId = 0;
    d.quality.supersample = 4;
    return luminance(renderer().render(d));
}

double error(const std::vector<float>& a, const std::vector<float>& b) {
    double e = 0;
    for (std::size_t i = 0; i < a.size(); ++i) e += std::abs(double(a[i]) - b[i]);
    return e / double(a.size());
}

// The same view as one frame without history (what a frame was before accumulation).
double plainError(float deg) {
    return error(luminance(renderer().render(orbitDesc(deg))), truth(orbitDesc(deg)));
}

TEST(Temporal, AutoAccumulatesASessionsVideoFramesAndNoOthers) {
    // quality.temporal auto (the default) runs the temporal pass for an H.264 frame with a
    // history, and for nothing else: a frame of another format, one without a history (a REST
    // render), or a supersampled one.
    const auto accumulated = [](core::ImageFormat format, std::uint64_t history, int ss) {
        core::FrameDesc d = orbitDesc(0);
        EXPECT_EQ(d.quality.temporal, core::Temporal::Auto);
        d.format = format;
        d.historyId = history;
        d.historyReset = true;
        d.quality.supersample = ss;
        const core::FrameImage f = renderer().render(d);
        EXPECT_TRUE(f.ok()) << f.error;
        return std::any_of(f.passes.begin(), f.passes.end(),
                           [](const auto& p) { return p.name == "temporal"; });
    };
    EXPECT_TRUE(accumulated(core::ImageFormat::H264, 41, 1));
    EXPECT_FALSE(accumulated(core::ImageFormat::Jpeg, 42, 1));
    EXPECT_FALSE(accumulated(core::ImageFormat::Png, 43, 1));
    EXPECT_FALSE(accumulated(core::ImageFormat::H264, 0, 1));
    EXPECT_FALSE(accumulated(core::ImageFormat::H264, 44, 2));
}

TEST(Temporal, AtRestTheHistoryConvergesTowardsTheSupersampledFrameAndDoesNotFlicker) {
    const std::vector<float> t = truth(orbitDesc(0));
    std::vector<std::vector<float>> frames;
    for (int i = 0; i < 24; ++i)
        frames.push_back(luminance(renderer().render(temporalDesc(0, 101))));
    const double plain = plainError(0), first = error(frames[0], t), rest = error(frames[15], t);
    double flicker = 0;
    for (int i = 17; i < 24; ++i) flicker += error(frames[i], frames[i - 1]);
    flicker /= 7;
    std::printf("at rest: plain %.5f, first %.5f, after 16 %.5f, flicker %.5f\n", plain, first,
                rest, flicker);
    EXPECT_LT(rest, 0.85 * plain);
    EXPECT_LT(flicker, 0.005);
    renderer().dropHistory(101);
}

TEST(Temporal, TheFirstFrameAfterACutIsNoWorseThanAFrameWithoutHistory) {
    for (int i = 0; i < 12; ++i) renderer().render(temporalDesc(0, 102));
    // Told: a cut message resets the history.
    core::FrameDesc cut = temporalDesc(120, 102);
    cut.historyReset = true;
    const double told = error(luminance(renderer().render(cut)), truth(orbitDesc(120)));
    // Not told: a jump of 120 degrees is seen as a cut.
    for (int i = 0; i < 12; ++i) renderer().render(temporalDesc(0, 103));
    const double seen =
        error(luminance(renderer().render(temporalDesc(120, 103))), truth(orbitDesc(120)));
    const double plain = plainError(120);
    std::printf("cut: plain %.5f, told %.5f, seen %.5f\n", plain, told, seen);
    EXPECT_LE(told, 1.05 * plain);
    EXPECT_LE(seen, 1.05 * plain);
    renderer().dropHistory(102);
    renderer().dropHistory(103);
}

// Moving, the history holds less (disocclusion behind the model, resampling blur); what it keeps
// still makes the moving frame better than one without history.
TEST(Temporal, WhileOrbitingTheDisoccludedAndMovingFrameIsBetterThanWithoutHistory) {
    // 45 degrees a second at 30 frames a second.
    constexpr float kStep = 1.5f;
    double taa = 0, plain = 0;
    for (int i = 0; i < 16; ++i) {
        const auto f = luminance(renderer().render(temporalDesc(kStep * float(i), 104)));
        if (i >= 12) {
            taa += error(f, truth(orbitDesc(kStep * float(i))));
            plain += plainError(kStep * float(i));
        }
    }
    std::printf("orbit: plain %.5f, temporal %.5f (frames 12-15)\n", plain / 4, taa / 4);
    EXPECT_LT(taa, 0.95 * plain);
    renderer().dropHistory(104);
}

TEST(Temporal, ASunThatMovesEveryFrameLeavesNoShadowTrailWorseThanNoHistory) {
    double taa = 0, plain = 0;
    for (int i = 0; i < 12; ++i) {
        const float a = glm::radians(30.0f + 3.0f * float(i));
        core::FrameDesc d = temporalDesc(0, 105);
        d.light.direction = {std::cos(a) * 0.6f, -0.72f, std::sin(a) * 0.6f};
        const auto f = luminance(renderer().render(d));
        if (i >= 8) {
            core::FrameDesc p = orbitDesc(0);
            p.light = d.light;
            taa += error(f, truth(p));
            plain += error(luminance(renderer().render(p)), truth(p));
        }
    }
    std::printf("moving sun: plain %.5f, temporal %.5f\n", plain / 4, taa / 4);
    EXPECT_LE(taa, 1.05 * plain);
    renderer().dropHistory(105);
}

TEST(Temporal, UpscaledFromTwoThirdsTheFrameHasTheAskedSizeAndNearlyTheNativeError) {
    core::FrameDesc d = temporalDesc(0, 106);
    d.quality.renderScale = 0.67f;
    core::FrameImage last;
    for (int i = 0; i < 16; ++i) last = renderer().render(d);
    ASSERT_TRUE(last.ok()) << last.error;
    EXPECT_EQ(last.stages[0].width, kW);
    EXPECT_EQ(last.stages[0].height, kH);
    const double up = error(luminance(last), truth(orbitDesc(0)));
    const double plain = plainError(0);
    std::printf("render_scale 0.67 after 16: %.5f, native without history %.5f\n", up, plain);
    EXPECT_LT(up, 1.1 * plain);
    // An intermediate stage comes at the asked size too.
    d.stages = {core::Stage::Normals};
    const auto normals = renderer().render(d);
    ASSERT_TRUE(normals.ok()) << normals.error;
    EXPECT_EQ(normals.stages[0].width, kW);
    renderer().dropHistory(106);
}

// Mean |difference| of neighbouring pixels' RGB (0..1): how much fine detail a stage holds.
double detail(const core::FrameImage& f) {
    EXPECT_TRUE(f.ok()) << f.error;
    const core::StageImage& s = f.stages.at(0);
    const std::uint8_t* p = s.pixels().data();
    double sum = 0;
    std::size_t n = 0;
    for (int y = 0; y + 1 < s.height; ++y)
        for (int x = 0; x + 1 < s.width; ++x)
            for (int c = 0; c < 3; ++c) {
                const int i = 4 * (y * s.width + x) + c;
                sum += std::abs(p[i] - p[i + 4]) + std::abs(p[i] - p[i + 4 * s.width]);
                n += 2;
            }
    return sum / double(n) / 255.0;
}

// A frame that joins a history reads the material textures sharper than its own pixels (the
// history integrates the detail its jittered samples see): its G-buffer normals carry more of
// the normal map than a frame of its own at the same view, which reads them at its pixels' level.
TEST(Temporal, AnAccumulatedFrameReadsTheMaterialTexturesSharperThanItsPixels) {
    core::FrameDesc plain = orbitDesc(0);
    plain.stages = {core::Stage::Normals};
    core::FrameDesc alone = temporalDesc(0, 0);  // temporal, but no history: not jittered
    alone.stages = plain.stages;
    core::FrameDesc joined = temporalDesc(0, 107);
    joined.stages = plain.stages;
    const double p = detail(renderer().render(plain));
    const double a = detail(renderer().render(alone));
    renderer().render(joined);
    const double j = detail(renderer().render(joined));
    std::printf("normals detail: plain %.5f, temporal without history %.5f, accumulated %.5f\n", p,
                a, j);
    EXPECT_NEAR(a, p, 0.02 * p);
    EXPECT_GT(j, 1.08 * p);
    renderer().dropHistory(107);
}

bool samePixels(const core::FrameImage& a, const core::FrameImage& b) {
    const auto pa = a.stages.at(0).pixels(), pb = b.stages.at(0).pixels();
    return std::equal(pa.begin(), pa.end(), pb.begin(), pb.end());
}

// quality.temporal_sharpen: the final pass sharpens the resolved frame, which the history never
// sees (a history sharpened on every frame would not change what it holds), within the range of
// each pixel and its 4 neighbours (no halo past an edge) and only with temporal accumulation.
TEST(Temporal, TheSharpenedFrameStaysWithinItsNeighboursAndLeavesTheHistoryAlone) {
    auto desc = [](int i, float sharpen, std::uint64_t id) {
        core::FrameDesc d = temporalDesc(1.5f * float(i), id);  // orbiting, 45 deg/s at 30/s
        d.quality.temporalSharpen = sharpen;
        return d;
    };
    core::FrameImage soft, sharp, softAfterSharp;
    for (int i = 0; i < 8; ++i) {
        soft = renderer().render(desc(i, 0.0f, 108));
        softAfterSharp = renderer().render(desc(i, i < 7 ? 1.0f : 0.0f, 109));
        sharp = renderer().render(desc(i, 1.0f, 110));
    }
    ASSERT_TRUE(soft.ok() && sharp.ok() && softAfterSharp.ok());
    EXPECT_TRUE(samePixels(softAfterSharp, soft)) << "the sharpening reached the history";
    const core::StageImage& a = soft.stages[0];
    const std::uint8_t* s = a.pixels().data();
    const std::uint8_t* t = sharp.stages[0].pixels().data();
    int outside = 0, changed = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            for (int c = 0; c < 3; ++c) {
                auto at = [&](int px, int py) {
                    px = std::clamp(px, 0, a.width - 1);
                    py = std::clamp(py, 0, a.height - 1);
                    return int(s[4 * (py * a.width + px) + c]);
                };
                const int v = at(x, y);
                const int lo = std::min({v, at(x - 1, y), at(x + 1, y), at(x, y - 1), at(x, y + 1)});
                const int hi = std::max({v, at(x - 1, y), at(x + 1, y), at(x, y - 1), at(x, y + 1)});
                const int w = t[4 * (y * a.width + x) + c];
                outside += w < lo - 1 || w > hi + 1;  // one code: the 8-bit rounding
                changed += w != v;
            }
    const double dSoft = detail(soft), dSharp = detail(sharp);
    std::printf("sharpening 1: %d channel values changed, %d outside their neighbours; detail "
                "%.5f -> %.5f\n", changed, outside, dSoft, dSharp);
    EXPECT_EQ(outside, 0);
    EXPECT_GT(changed, kW * kH / 4);
    EXPECT_GT(dSharp, 1.05 * dSoft);
    // Without temporal accumulation the knob changes nothing.
    core::FrameDesc plain = orbitDesc(0), plainSharp = orbitDesc(0);
    plainSharp.quality.temporalSharpen = 1.0f;
    EXPECT_TRUE(samePixels(renderer().render(plainSharp), renderer().render(plain)));
    for (std::uint64_t id : {108, 109, 110}) renderer().dropHistory(id);
}

TEST(Temporal, HistoriesHoldTheirMemoryUntilDropped) {
    const std::uint64_t before = renderer().historyBytes();
    renderer().render(temporalDesc(0, 107));
    // Two of each target (read and written): RGBA16F colour and R16F depth.
    EXPECT_EQ(renderer().historyBytes() - before, std::uint64_t(2) * kW * kH * (8 + 2));
    renderer().dropHistory(107);
    EXPECT_EQ(renderer().historyBytes(), before);
}

// The resolve alone, on inputs holding NaN and Inf: what it writes is finite, so a bad value of
// any pass cannot live on in a history.
TEST(Temporal, NanAndInfInTheFrameOrTheHistoryNeverReachTheResolvedHistory) {
    renderer();  // a context
    constexpr int n = 8;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    // Identity matrices: every pixel's depth 0.5 is view depth 1 now and in the history, which
    // holds 4 samples of 0.5 grey.
    std::vector<float> colour(n * n * 4, 0.5f), history(n * n * 4, 0.5f), depth(n * n, 0.5f),
        histDepth(n * n, 1.0f);
    for (int i = 0; i < n * n; ++i) history[4 * i + 3] = 4.0f;
    for (int i = 0; i < n * n; i += 3) {
        colour[4 * i] = nan;
        colour[4 * i + 1] = inf;
        history[4 * i + 2] = nan;
        history[4 * i + 3] = inf;  // its sample count
    }
    auto tex = [](GLenum fmt, GLenum layout, const std::vector<float>& v) {
        gl::Texture t = gl::Texture::create2D(fmt, n, n);
        t.setFilter(GL_LINEAR, GL_LINEAR);
        t.upload(v.data(), layout, GL_FLOAT);
        return t;
    };
    gl::Texture cur = tex(GL_RGBA16F, GL_RGBA, colour), hist = tex(GL_RGBA16F, GL_RGBA, history);
    gl::Texture z = tex(GL_R32F, GL_RED, depth), hz = tex(GL_R16F, GL_RED, histDepth);
    gl::Texture out = gl::Texture::create2D(GL_RGBA16F, n, n);
    gl::Texture outDepth = gl::Texture::create2D(GL_R16F, n, n);
    gpu::FrameUniforms u{};
    u.invViewProj = glm::mat4(1.0f);
    gpu::TemporalUniforms t{};
    t.viewProj = t.prevViewProj = glm::mat4(1.0f);
    t.jitter = {0.25f, -0.25f, 1.0f, 0.0f};
    t.size = {float(n), float(n), float(n), float(n)};
    t.params = {16.0f, 1.25f, 2.0f, 0.0f};
    gl::Buffer fu = gl::Buffer::create(sizeof u), tu = gl::Buffer::create(sizeof t);
    fu.upload(&u, sizeof u);
    tu.upload(&t, sizeof t);
    gl::bindUniformBlock(gpu::kUboFrame, fu);
    gl::bindUniformBlock(gpu::kUboTemporal, tu);
    gl::bindTexture(gpu::kTexDepth, z);
    gl::bindTexture(gpu::kTexInput, cur);
    gl::bindTexture(gpu::kTexHistory, hist);
    gl::bindTexture(gpu::kTexHistoryDepth, hz);
    gl::bindImage(gpu::kImgOut, out, GL_WRITE_ONLY);
    gl::bindImage(gpu::kImgOutDepth, outDepth, GL_WRITE_ONLY);
    gl::Program p = gl::Program::compute("temporal.comp");
    gl::dispatch(p, 1, 1);
    std::vector<float> result(n * n * 4, 0.0f);
    glGetTextureImage(out.get(), 0, GL_RGBA, GL_FLOAT, GLsizei(result.size() * sizeof(float)),
                      result.data());
    int bad = 0, used = 0;
    for (std::size_t i = 0; i < result.size(); ++i) bad += !std::isfinite(result[i]);
    for (int i = 0; i < n * n; ++i) used += result[4 * i + 3] > 1.5f;  // history was taken
    EXPECT_EQ(bad, 0);
    EXPECT_GT(used, 0) << "the history was never used: the test would prove nothing";
}

}  // namespace
