// The pass table (renderer/FrameGraph.h): the passes a request runs follow from what each row
// reads, and each row's reads are exactly the samplers its shader uses.
#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "renderer/FrameGraph.h"
#include "renderer/gl/Gl.h"

namespace bodhi::render {
namespace {

using protocol::Stage;

StageSet stages(std::initializer_list<Stage> list) {
    StageSet s;
    for (Stage st : list) s.set(static_cast<std::size_t>(st));
    return s;
}

std::set<std::string> names(PassSet run) {
    std::set<std::string> out;
    for (const PassInfo& p : kPasses)
        if (run[static_cast<std::size_t>(p.id)]) out.insert(std::string(p.name));
    return out;
}

TEST(FrameGraph, RowsAreInTheirIdOrderAndEveryReadIsWrittenAboveOrIsAnInput) {
    Resources written{Resource::Sky, Resource::Irradiance, Resource::Noise,
                      Resource::SkyBackground, Resource::EnvBrdf};  // the inputs no pass writes
    for (std::size_t i = 0; i < kPassCount; ++i) {
        const PassInfo& p = kPasses[i];
        EXPECT_EQ(static_cast<std::size_t>(p.id), i) << p.name;
        for (std::size_t r = 0; r < kResourceCount; ++r)
            if (p.reads.has(Resource(r))) {
                EXPECT_TRUE(written.has(Resource(r)))
                    << p.name << " reads resource " << r << " before any row writes it";
            }
        written.add(p.writes);
    }
}

TEST(FrameGraph, EachStageIsWrittenByExactlyOnePassNamedAfterItWhereItWritesOneStage) {
    for (std::size_t s = 0; s < protocol::kStageCount; ++s) {
        const Stage stage = static_cast<Stage>(s);
        int writers = 0;
        for (const PassInfo& p : kPasses) {
            if (!p.writes.has(stageResource(stage))) continue;
            ++writers;
            int stagesWritten = 0;
            for (std::size_t t = 0; t < protocol::kStageCount; ++t)
                stagesWritten += p.writes.has(stageResource(static_cast<Stage>(t)));
            if (stagesWritten == 1) {
                EXPECT_EQ(p.name, protocol::stageName(stage));
            }
        }
        EXPECT_EQ(writers, 1) << protocol::stageName(stage);
    }
}

TEST(FrameGraph, AStageRunsOnlyThePassesItIsComputedFrom) {
    EXPECT_EQ(names(passesFor(stages({Stage::Depth}))), std::set<std::string>{"gbuffer"});
    EXPECT_EQ(names(passesFor(stages({Stage::ShadowMoments}))),
              std::set<std::string>{"shadow_moments"});
    EXPECT_EQ(names(passesFor(stages({Stage::Ssao}))),
              (std::set<std::string>{"gbuffer", "ssao_raw", "ssao"}));
    EXPECT_EQ(names(passesFor(stages({Stage::Specular}))),
              (std::set<std::string>{"gbuffer", "shadow_moments", "shadow", "specular"}));
    EXPECT_EQ(names(passesFor(stages({Stage::Reflection}))),
              (std::set<std::string>{"gbuffer", "sky_visibility", "sky_occlusion",
                                     "sky_occlusion_up", "reflection"}));
    EXPECT_EQ(names(passesFor(stages({Stage::Diffuse}))),
              (std::set<std::string>{"gbuffer", "sky_visibility", "sky_occlusion",
                                     "sky_occlusion_up", "diffuse"}));
    // The final image reads every stage's work, directly or not: every pass runs.
    EXPECT_EQ(passesFor(stages({Stage::Final})).count(), kPassCount);
    // post_grade reads diffuse and reflection itself (not only through composite).
    EXPECT_TRUE(passInfo(PassId::PostGrade).reads.has(Resource::Diffuse));
    EXPECT_TRUE(passInfo(PassId::PostGrade).reads.has(Resource::Reflection));
}

TEST(FrameGraph, WithSkyOcclusionTheFinalLeavesSsaoUnreadUnlessItsStageIsAskedFor) {
    // Sky occlusion is the ambient's occlusion: SSAO would count it twice.
    const PassSet on = passesFor(stages({Stage::Final}), unreadWith(true));
    EXPECT_EQ(on.count(), kPassCount - 2);
    EXPECT_FALSE(on[static_cast<std::size_t>(PassId::SsaoRaw)]);
    EXPECT_FALSE(on[static_cast<std::size_t>(PassId::Ssao)]);
    EXPECT_TRUE(on[static_cast<std::size_t>(PassId::SkyOcclusion)]);
    EXPECT_EQ(passesFor(stages({Stage::Final}), unreadWith(false)).count(), kPassCount);
    EXPECT_EQ(passesFor(stages({Stage::Final, Stage::Ssao}), unreadWith(true)).count(), kPassCount);
    EXPECT_FALSE(withDependencies(stages({Stage::Final}), unreadWith(true))
                     [static_cast<std::size_t>(Stage::Ssao)]);
    // The shader keeps its sampler, so the row keeps declaring it (the sampler test below).
    EXPECT_TRUE(passInfo(PassId::PostGrade).reads.has(Resource::Ssao));
}

// The passes of a served frame (final only, sky occlusion on, the moments and sky maps reused)
// and where BarrierTracker puts barriers between them, as Pipeline::execute drives it with
// passWrites. `aliased`: sky occlusion at scale 1, where the up pass does not run and the sky
// occlusion is the traced texture. `computeRaster` false: the G-buffer through the raster units;
// `computePasses` false: the screen passes as fragment shaders.
struct ServedFrameBarriers {
    std::vector<std::string> before;  ///< the passes a barrier falls before
    bool pendingAtEnd = false;        ///< whether the encoder and readback need one
};
ServedFrameBarriers barriersOfServedFrame(bool aliased, bool computeRaster,
                                          bool computePasses = true) {
    static const char objects[kResourceCount] = {};  // one address per resource
    const auto objectOf = [aliased](Resource r) -> const void* {
        if (aliased && r == Resource::SkyOcclusion) r = Resource::SkyOcclusionRaw;
        return &objects[static_cast<std::size_t>(r)];
    };
    const PassSet run = passesFor(stages({Stage::Final}), unreadWith(true));
    BarrierTracker tracker;
    ServedFrameBarriers out;
    for (const PassInfo& p : kPasses) {
        if (!run[static_cast<std::size_t>(p.id)] || p.id == PassId::ShadowMoments ||
            p.id == PassId::SkyVisibility || (aliased && p.id == PassId::SkyOcclusionUp))
            continue;
        if (tracker.needed(p, objectOf)) {
            out.before.emplace_back(p.name);
            tracker.barrier();
        }
        tracker.ran(p, passWrites(p.id, computePasses, computeRaster), objectOf);
    }
    out.pendingAtEnd = tracker.pending();
    return out;
}

TEST(FrameGraph, BarriersFallOnlyWhereAPassReadsWhatAnEarlierOneWrote) {
    using Names = std::vector<std::string>;
    // Shadow and sky occlusion read only the G-buffer, behind its own barrier; diffuse, specular
    // and reflection only what the barrier before diffuse made visible; the light cull's own
    // barrier covers them all for the composite. The final's stores need one before the encoder.
    const ServedFrameBarriers compute = barriersOfServedFrame(false, true);
    EXPECT_EQ(compute.before, (Names{"sky_occlusion_up", "diffuse", "post_grade", "final"}));
    EXPECT_TRUE(compute.pendingAtEnd);
    // Through the alias, diffuse still waits for the traced sky occlusion it reads.
    EXPECT_EQ(barriersOfServedFrame(true, true).before, (Names{"diffuse", "post_grade", "final"}));
    // A G-buffer drawn by the raster units is in a framebuffer the shadow pass sees unaided.
    EXPECT_EQ(barriersOfServedFrame(false, false).before, compute.before);
    // Fragment-shader screen passes draw framebuffers too: no barrier anywhere, none at the end.
    for (bool computeRaster : {true, false}) {
        const ServedFrameBarriers fragment = barriersOfServedFrame(false, computeRaster, false);
        EXPECT_TRUE(fragment.before.empty()) << fragment.before.front();
        EXPECT_FALSE(fragment.pendingAtEnd);
    }
    // Overwriting what a pass since the last barrier read needs one too (write after read),
    // whoever wrote; a pass behind its own barrier leaves nothing to order.
    static const char a = 0, b = 0;
    const auto objectOf = [](Resource r) -> const void* { return r == Resource::Depth ? &a : &b; };
    BarrierTracker t;
    PassInfo reader{PassId::Shadow, "reader", "", {Resource::Depth}, {Resource::Shadow}};
    PassInfo writer{PassId::GBuffer, "writer", "", {}, {Resource::Depth}};
    t.ran(reader, PassWrites::Coherent, objectOf);
    EXPECT_TRUE(t.needed(writer, objectOf));
    t.ran(writer, PassWrites::BehindBarrier, objectOf);
    EXPECT_FALSE(t.needed(writer, objectOf));
    EXPECT_FALSE(t.pending());
}

TEST(FrameGraph, WithDependenciesAddsTheStagesAStageIsComputedFrom) {
    EXPECT_EQ(withDependencies(stages({Stage::Shadow})),
              stages({Stage::Depth, Stage::Normals, Stage::ShadowMoments, Stage::Shadow}));
    EXPECT_EQ(withDependencies(stages({Stage::ShadowMoments})), stages({Stage::ShadowMoments}));
}

// The samplers common.glsl declares, by the texture unit each is bound to.
int unitOfSampler(const std::string& name) {
    static const std::map<std::string, int> units = {
        {"tDepth", gpu::kTexDepth},
        {"tNormals", gpu::kTexNormals},
        {"tAlbedo", gpu::kTexAlbedo},
        {"tMoments", gpu::kTexShadowMoments},
        {"tShadow", gpu::kTexShadow},
        {"tSky", gpu::kTexSky},
        {"tSsao", gpu::kTexSsao},
        {"tDiffuse", gpu::kTexDiffuse},
        {"tSpecular", gpu::kTexSpecular},
        {"tReflection", gpu::kTexReflection},
        {"tComposite", gpu::kTexComposite},
        {"tNoise", gpu::kTexNoise},
        {"tInput", gpu::kTexInput},
        {"tEmissive", gpu::kTexEmissive},
        {"tIrradiance", gpu::kTexIrradiance},
        {"tSkyVisibility", gpu::kTexSkyVisibility},
        {"tSkyOcclusion", gpu::kTexSkyOcclusion},
        {"tSkyBackground", gpu::kTexSkyBackground},
        {"tEnvBrdf", gpu::kTexEnvBrdf},
    };
    auto it = units.find(name);
    return it == units.end() ? -1 : it->second;
}

TEST(FrameGraph, EachRowReadsExactlyTheSamplersItsShaderUses) {
    const std::regex sampler(
        R"(\bt(Depth|Normals|Albedo|Moments|Shadow|Sky|Ssao|Diffuse|Specular|Reflection|Composite|Noise|Input|Emissive|Irradiance|SkyVisibility|SkyOcclusion|SkyBackground|EnvBrdf)\b)");
    int checked = 0;
    for (const PassInfo& p : kPasses) {
        if (p.shader.empty()) continue;
        const std::string src(gl::shaderSource(p.shader));
        ASSERT_FALSE(src.empty()) << p.shader << " is not embedded";
        std::set<int> used, declared;
        for (std::sregex_iterator it(src.begin(), src.end(), sampler), end; it != end; ++it)
            used.insert(unitOfSampler(it->str()));
        for (std::size_t r = 0; r < kResourceCount; ++r)
            if (p.reads.has(Resource(r)) && textureUnit(Resource(r)) >= 0)
                declared.insert(textureUnit(Resource(r)));
        EXPECT_EQ(used, declared) << p.name << " (" << p.shader << ")";
        ++checked;
    }
    EXPECT_GE(checked, 10);
}

}  // namespace
}  // namespace bodhi::render
