// The pass table (renderer/FrameGraph.h): the passes a request runs follow from what each row
// reads, and each row's reads are exactly the samplers its shader uses.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "renderer/FrameGraph.h"
#include "renderer/gl/Gl.h"

namespace bodhi::render {
namespace {

using core::Stage;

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

// The frame rows (not the view and encoders, which run per stage read back).
std::size_t frameRows() {
    std::size_t n = 0;
    for (const PassInfo& p : kPasses) n += p.phase == Phase::Frame;
    return n;
}

TEST(FrameGraph, RowsAreInTheirIdOrderAndEveryReadIsWrittenAboveOrIsAnInput) {
    Resources written{Resource::History, Resource::HistoryDepth};  // by the frame before
    for (const ResourceInfo& r : kResources)
        if (r.storage == Storage::Input) written.add(r.id);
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
    for (std::size_t s = 0; s < core::kStageCount; ++s) {
        const Stage stage = static_cast<Stage>(s);
        int writers = 0;
        for (const PassInfo& p : kPasses) {
            if (!p.writes.has(stageResource(stage))) continue;
            ++writers;
            int stagesWritten = 0;
            for (std::size_t t = 0; t < core::kStageCount; ++t)
                stagesWritten += p.writes.has(stageResource(static_cast<Stage>(t)));
            if (stagesWritten == 1) {
                EXPECT_EQ(p.name, core::stageName(stage));
            }
        }
        EXPECT_EQ(writers, 1) << core::stageName(stage);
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
    // The final image reads every stage's work, directly or not: every frame row runs.
    EXPECT_EQ(passesFor(stages({Stage::Final})).count(), frameRows());
    EXPECT_EQ(frameRows(), 16u);
    // post_grade reads diffuse and reflection itself (not only through composite).
    EXPECT_TRUE(passInfo(PassId::PostGrade).reads.has(Resource::Diffuse));
    EXPECT_TRUE(passInfo(PassId::PostGrade).reads.has(Resource::Reflection));
}

TEST(FrameGraph, WithSkyOcclusionTheFinalLeavesSsaoUnreadUnlessItsStageIsAskedFor) {
    // Sky occlusion is the ambient's occlusion: SSAO would count it twice.
    const PassSet on = passesFor(stages({Stage::Final}), unreadWith(true));
    EXPECT_EQ(on.count(), frameRows() - 2);
    EXPECT_FALSE(on[static_cast<std::size_t>(PassId::SsaoRaw)]);
    EXPECT_FALSE(on[static_cast<std::size_t>(PassId::Ssao)]);
    EXPECT_TRUE(on[static_cast<std::size_t>(PassId::SkyOcclusion)]);
    EXPECT_EQ(passesFor(stages({Stage::Final}), unreadWith(false)).count(), frameRows());
    EXPECT_EQ(passesFor(stages({Stage::Final, Stage::Ssao}), unreadWith(true)).count(),
              frameRows());
    EXPECT_FALSE(withDependencies(stages({Stage::Final}),
                                  unreadWith(true))[static_cast<std::size_t>(Stage::Ssao)]);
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
        if (r == Resource::Resolved) r = Resource::Graded;  // temporal off
        return &objects[static_cast<std::size_t>(r)];
    };
    const PassSet run = passesFor(stages({Stage::Final}), unreadWith(true));
    const FrameFacts facts{.computePasses = computePasses,
                           .computeRaster = computeRaster,
                           .skyOcclusion = true,
                           .skyOcclusionScale = aliased ? 1 : 2};
    BarrierTracker tracker;
    ServedFrameBarriers out;
    for (const PassInfo& p : kPasses) {
        if (!run[static_cast<std::size_t>(p.id)] || p.reusable || skipped(p, facts)) continue;
        if (tracker.needed(p, objectOf)) {
            out.before.emplace_back(p.name);
            tracker.barrier();
        }
        tracker.ran(p, passWrites(p, facts), objectOf);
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
    const PassInfo reader{.id = PassId::Shadow,
                          .name = "reader",
                          .reads = {Resource::Depth},
                          .writes = {Resource::Shadow}};
    const PassInfo writer{.id = PassId::GBuffer, .name = "writer", .writes = {Resource::Depth}};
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
        {"tHistory", gpu::kTexHistory},
        {"tHistoryDepth", gpu::kTexHistoryDepth},
    };
    auto it = units.find(name);
    return it == units.end() ? -1 : it->second;
}

TEST(FrameGraph, EachRowReadsExactlyTheSamplersItsShaderUses) {
    const std::regex sampler(
        R"(\bt(Depth|Normals|Albedo|Moments|Shadow|Sky|Ssao|Diffuse|Specular|Reflection|Composite|Noise|Input|Emissive|Irradiance|SkyVisibility|SkyOcclusion|SkyBackground|EnvBrdf|History|HistoryDepth)\b)");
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

TEST(FrameGraph, ResourceRowsAreInEnumOrderWithDistinctNames) {
    std::set<std::string_view> seen;
    for (std::size_t i = 0; i < kResourceCount; ++i) {
        EXPECT_EQ(static_cast<std::size_t>(kResources[i].id), i) << kResources[i].name;
        EXPECT_TRUE(seen.insert(kResources[i].name).second) << kResources[i].name;
    }
    // Each stage's buffer is the resource of its name.
    for (std::size_t s = 0; s < core::kStageCount; ++s) {
        const auto stage = static_cast<Stage>(s);
        EXPECT_EQ(resourceInfo(stageResource(stage)).name, core::stageName(stage));
    }
}

TEST(FrameGraph, EveryResourceButTheInputsHasExactlyOneWriterAndOutputsOnlyOutputRows) {
    for (const ResourceInfo& r : kResources) {
        int writers = 0;
        for (const PassInfo& p : kPasses) {
            if (!p.writes.has(r.id)) continue;
            ++writers;
            if (r.storage == Storage::Output) {
                EXPECT_EQ(p.phase, Phase::Output) << r.name;
            }
        }
        // A session's history is written by the frame before (as this frame's resolve).
        const bool history = r.id == Resource::History || r.id == Resource::HistoryDepth;
        EXPECT_EQ(writers, r.storage == Storage::Input || history ? 0 : 1) << r.name;
        // A sampled resource has a unit; buffers and streams are not sampled.
        const bool sampled = r.format != Format::Buffer && r.format != Format::Bytes;
        EXPECT_EQ(r.unit >= 0, sampled) << r.name;
    }
}

TEST(FrameGraph, AScreenRowNamesItsShaderAndWritesOnePooledTarget) {
    int screens = 0;
    for (const PassInfo& p : kPasses) {
        const bool pooled =
            p.writes.count() == 1 && resourceInfo(p.writes.first()).storage == Storage::Pooled;
        if (p.recorder == Recorder::Screen || p.recorder == Recorder::View) {
            ++screens;
            EXPECT_FALSE(p.shader.empty()) << p.name;
            EXPECT_TRUE(pooled) << p.name;
            const Format f = resourceInfo(p.writes.first()).format;
            EXPECT_TRUE(f == Format::Rgba16f || f == Format::Rgba8) << p.name;
            EXPECT_EQ(p.writeKind, WriteKind::Screen) << p.name;
        } else {
            // The other recorders allocate what they write themselves, or write a stream.
            EXPECT_FALSE(pooled) << p.name;
        }
        // A skip that aliases names a resource the row reads (what its write is instead).
        if (p.hasSkippedAlias) {
            EXPECT_TRUE(p.reads.has(p.skippedAlias)) << p.name;
        }
    }
    EXPECT_EQ(screens, 12);
}

TEST(FrameGraph, SkipRulesFollowTheFrame) {
    const FrameFacts off{.skyOcclusion = false, .skyOcclusionScale = 1};
    const FrameFacts traced{.skyOcclusion = true, .skyOcclusionScale = 1};
    const FrameFacts halved{.skyOcclusion = true, .skyOcclusionScale = 2};
    EXPECT_TRUE(skipped(passInfo(PassId::SkyVisibility), off));
    EXPECT_FALSE(skipped(passInfo(PassId::SkyVisibility), traced));
    EXPECT_TRUE(skipped(passInfo(PassId::SkyOcclusionUp), traced));
    EXPECT_FALSE(skipped(passInfo(PassId::SkyOcclusionUp), halved));
    for (const PassInfo& p : kPasses)
        if (p.skip == Skip::Never) {
            EXPECT_FALSE(skipped(p, off)) << p.name;
        }
}

std::string joined(Resources rs) {
    std::string out;
    for (const ResourceInfo& r : kResources)
        if (rs.has(r.id)) out += (out.empty() ? "" : ", ") + std::string(r.name);
    return out.empty() ? "-" : out;
}

// The pass table as docs/pipeline.md shows it, made from kPasses and kResources.
std::string passTableMarkdown() {
    static constexpr std::array<std::string_view, 5> writeKinds = {
        "screen (stores: barrier before readers; fragment: none)",
        "raster units, or the compute raster's own barrier", "raster units", "own barrier",
        "image stores: barrier before readers"};
    static constexpr std::array<std::string_view, 4> skips = {
        "", "skipped with sky occlusion off",
        "skipped at sky_occlusion_scale 1 (its write is sky_occlusion_raw)",
        "skipped with temporal off (resolved is graded)"};
    std::ostringstream md;
    md << "| # | pass | shader | reads | writes | ordering | when |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < kPassCount; ++i) {
        const PassInfo& p = kPasses[i];
        std::string when = p.phase == Phase::Output ? "per stage read back" : "as stages need";
        if (p.skip != Skip::Never) when += "; " + std::string(skips[std::size_t(p.skip)]);
        if (p.reusable) when += "; reused while its inputs hold";
        md << "| " << i + 1 << " | `" << p.name << "` | "
           << (p.shader.empty() ? "(several programs)" : "`" + std::string(p.shader) + "`") << " | "
           << joined(p.reads) << " | " << joined(p.writes) << " | "
           << writeKinds[std::size_t(p.writeKind)] << " | " << when << " |\n";
    }
    static constexpr std::array<std::string_view, 5> storages = {
        "input", "its pass", "the session (kept between frames)", "pooled", "caller's buffer"};
    static constexpr std::array<std::string_view, 12> formats = {"RGBA16F",
                                                                 "RGBA8",
                                                                 "RG16F",
                                                                 "RG32F",
                                                                 "RGBA32F",
                                                                 "R16F",
                                                                 "D24S8 (raster) / R32F (compute)",
                                                                 "RG32F (VSM) / RGBA32F (EVSM)",
                                                                 "DEPTH16 array",
                                                                 "RGBA16F cube",
                                                                 "storage buffers",
                                                                 "bytes"};
    static constexpr std::array<std::string_view, 7> extents = {
        "render size",
        "asked size",
        "render size / sky_occlusion_scale",
        "shadow_map_size²",
        "sky_occlusion_size², a layer per direction",
        "a list per 16x16 tile",
        "its own"};
    md << "\n| resource | made by | format | size |\n|---|---|---|---|\n";
    for (const ResourceInfo& r : kResources)
        md << "| `" << r.name << "` | " << storages[std::size_t(r.storage)] << " | "
           << formats[std::size_t(r.format)] << (r.topDown ? ", rows top-down" : "") << " | "
           << extents[std::size_t(r.extent)] << " |\n";
    return md.str();
}

// docs/pipeline.md shows the table between two markers; BODHI_UPDATE_DOCS=1 rewrites it.
TEST(FrameGraph, PipelineDocShowsThePassTableAsItIs) {
    const std::string path = BODHI_TEST_DATA_DIR "/../../../docs/pipeline.md";
    std::ifstream in(path);
    ASSERT_TRUE(in) << path;
    std::stringstream buf;
    buf << in.rdbuf();
    std::string doc = buf.str();
    const std::string begin = "<!-- pass-table:begin -->\n", end = "<!-- pass-table:end -->";
    const auto b = doc.find(begin), e = doc.find(end);
    ASSERT_NE(b, std::string::npos);
    ASSERT_NE(e, std::string::npos);
    const std::string shown = doc.substr(b + begin.size(), e - b - begin.size());
    const std::string table = passTableMarkdown();
    if (shown != table && std::getenv("BODHI_UPDATE_DOCS")) {
        doc.replace(b + begin.size(), e - b - begin.size(), table);
        std::ofstream(path) << doc;
        return;
    }
    EXPECT_EQ(shown, table) << "run this test with BODHI_UPDATE_DOCS=1 to rewrite the table";
}

}  // namespace
}  // namespace bodhi::render
