#pragma once
// The frame as two tables. kResources says what every buffer is: its texture unit, who allocates
// it, its format and the size it takes. kPasses says, one row per pass in the order they run,
// everything about a pass: what it reads and writes, how its writes reach the passes after it,
// when it may be skipped or its writes reused, and the object that records it. Pipeline drives
// allocation, binding, barriers, skipping and execution from these rows alone, and tests check
// each row against the samplers its shader really uses, so a pass cannot read something it does
// not declare. GL-free: unit-tested without a GPU.
//
// A new screen pass is one row here (its shader's `shade()` body named in it, its one write a
// pooled resource), its shader file, and a test.
#include <array>
#include <bit>
#include <bitset>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "core/Stage.h"
#include "renderer/gpu/Shared.h"

namespace bodhi::render {

/// What passes read and write. Named in kResources below, in this order.
enum class Resource : std::uint8_t {
    Depth,
    Normals,
    Albedo,
    Emissive,
    ShadowMoments,
    Shadow,
    Diffuse,
    Specular,
    Reflection,
    LightTiles,
    Composite,
    SsaoRaw,
    Ssao,
    Graded,
    Final,
    Sky,
    Irradiance,
    Noise,
    SkyVisibility,
    SkyOcclusionRaw,
    SkyOcclusion,
    SkyBackground,
    EnvBrdf,
    View,
    Shown,
    JpegStream,
    Nv12,
    History,
    HistoryDepth,
    Resolved,
    ResolvedDepth,
};
inline constexpr std::size_t kResourceCount = 31;

/// Who makes a resource.
enum class Storage : std::uint8_t {
    Input,  ///< the frame's environment (sky, irradiance, background) or made once (noise, BRDF)
    Pass,   ///< the pass that writes it allocates it (format below: what it allocates)
    /// a session's, kept between its frames (the temporal history; the pass that uses it makes
    /// it, the renderer keeps it per FrameDesc::historyId)
    Session,
    Pooled,  ///< the pipeline allocates it, of `format` at `extent`, and hands it to its writer
    Output,  ///< a readback buffer the caller supplies (encoded streams)
};

/// Texel formats, named GL-free (gl::internalFormat maps them).
enum class Format : std::uint8_t {
    Rgba16f,
    Rgba8,
    Rg16f,
    Rg32f,
    Rgba32f,
    R16f,
    /// Per path: D24S8 through the raster units, R32F through the compute rasteriser.
    DepthOfRaster,
    /// Per filter: RG32F for VSM (fp16 would bias the variance), RGBA32F for EVSM's 4 moments.
    MomentsOfFilter,
    Depth16Array,  ///< one layer per sky direction, read through a shadow sampler
    Cube,          ///< the sky's cube map (fp16)
    Buffer,        ///< storage buffers
    Bytes,         ///< an encoded stream in a readback buffer
};

/// The size a resource takes.
enum class Extent : std::uint8_t {
    Render,     ///< the size the frame renders at (the asked size x quality.supersample)
    Output,     ///< the asked size
    SkyTraced,  ///< Render over quality.sky_occlusion_scale (rounded up)
    ShadowMap,  ///< quality.shadow_map_size squared
    SkyMap,     ///< quality.sky_occlusion_size squared, quality.sky_occlusion_directions layers
    Tiles,      ///< one entry per 16 x 16 tile of Render
    Fixed,      ///< made once at its own size
};

struct ResourceInfo {
    Resource id;
    std::string_view name;
    int unit;  ///< the texture unit it is read from (Shared.h); -1: not a sampled texture
    Storage storage;
    Format format;
    Extent extent;
    bool topDown = false;  ///< rows stored top-down (what is read back), else bottom-up as GL
};

// One row per resource, in enum order. The G-buffer (depth, normals, albedo, emissive) is 20
// bytes a pixel, and emissive is written only for scenes that have emission or occlusion. The
// intermediate targets that only a pass's generic input reads (SsaoRaw, SkyOcclusionRaw,
// Graded, Final) are read at kTexInput.
inline constexpr std::array<ResourceInfo, kResourceCount> kResources = {{
    {Resource::Depth, "depth", gpu::kTexDepth, Storage::Pass, Format::DepthOfRaster,
     Extent::Render},
    // rgb: world normal after normal and relief mapping; w: roughness
    {Resource::Normals, "normals", gpu::kTexNormals, Storage::Pass, Format::Rgba16f,
     Extent::Render},
    // rgb: base colour; a: metallic and F0 in one value (encodeSpecular)
    {Resource::Albedo, "albedo", gpu::kTexAlbedo, Storage::Pass, Format::Rgba16f, Extent::Render},
    // rgb: emitted radiance; a: material occlusion
    {Resource::Emissive, "emissive", gpu::kTexEmissive, Storage::Pass, Format::Rgba16f,
     Extent::Render},
    {Resource::ShadowMoments, "shadow_moments", gpu::kTexShadowMoments, Storage::Pass,
     Format::MomentsOfFilter, Extent::ShadowMap},
    {Resource::Shadow, "shadow", gpu::kTexShadow, Storage::Pooled, Format::Rgba16f, Extent::Render},
    {Resource::Diffuse, "diffuse", gpu::kTexDiffuse, Storage::Pooled, Format::Rgba16f,
     Extent::Render},
    {Resource::Specular, "specular", gpu::kTexSpecular, Storage::Pooled, Format::Rgba16f,
     Extent::Render},
    {Resource::Reflection, "reflection", gpu::kTexReflection, Storage::Pooled, Format::Rgba16f,
     Extent::Render},
    // the point lights and each tile's list (storage buffers kSsboLights, kSsboTiles)
    {Resource::LightTiles, "light_tiles", -1, Storage::Pass, Format::Buffer, Extent::Tiles},
    {Resource::Composite, "composite", gpu::kTexComposite, Storage::Pooled, Format::Rgba16f,
     Extent::Render},
    // occlusion before the depth-aware blur
    {Resource::SsaoRaw, "ssao_raw", gpu::kTexInput, Storage::Pooled, Format::Rgba16f,
     Extent::Render},
    {Resource::Ssao, "ssao", gpu::kTexSsao, Storage::Pooled, Format::Rgba16f, Extent::Render},
    // exposed, tone-mapped and graded colour before the edge blur
    {Resource::Graded, "graded", gpu::kTexInput, Storage::Pooled, Format::Rgba16f, Extent::Render},
    // the frame as served: 8-bit, rows top-down
    {Resource::Final, "final", gpu::kTexInput, Storage::Pooled, Format::Rgba8, Extent::Output,
     true},
    {Resource::Sky, "sky", gpu::kTexSky, Storage::Input, Format::Cube, Extent::Fixed},
    {Resource::Irradiance, "irradiance", gpu::kTexIrradiance, Storage::Input, Format::Rgba32f,
     Extent::Fixed},
    // the SSAO rotation noise
    {Resource::Noise, "noise", gpu::kTexNoise, Storage::Input, Format::Rg16f, Extent::Fixed},
    // depth maps of the scene from the sky's directions
    {Resource::SkyVisibility, "sky_visibility", gpu::kTexSkyVisibility, Storage::Pass,
     Format::Depth16Array, Extent::SkyMap},
    // the share of the sky's light that reaches a pixel, at one pixel in scale²
    {Resource::SkyOcclusionRaw, "sky_occlusion_raw", gpu::kTexInput, Storage::Pooled,
     Format::Rgba16f, Extent::SkyTraced},
    // the same for every pixel, upsampled by depth and normal
    {Resource::SkyOcclusion, "sky_occlusion", gpu::kTexSkyOcclusion, Storage::Pooled,
     Format::Rgba16f, Extent::Render},
    // the lat-long sky: the background behind geometry
    {Resource::SkyBackground, "sky_background", gpu::kTexSkyBackground, Storage::Input,
     Format::Rgba16f, Extent::Fixed},
    // the split-sum environment BRDF table (EnvBrdf.h)
    {Resource::EnvBrdf, "env_brdf", gpu::kTexEnvBrdf, Storage::Input, Format::Rg32f, Extent::Fixed},
    // the 8-bit display view of a stage read back (rows top-down)
    {Resource::View, "view", gpu::kTexInput, Storage::Pooled, Format::Rgba8, Extent::Output, true},
    // what an output row is given: the stage a view shows, the view an encoder codes
    {Resource::Shown, "shown", gpu::kTexInput, Storage::Input, Format::Rgba8, Extent::Output},
    {Resource::JpegStream, "jpeg_stream", -1, Storage::Output, Format::Bytes, Extent::Output},
    {Resource::Nv12, "nv12", -1, Storage::Output, Format::Bytes, Extent::Output},
    // the resolved colour of the session's last frame (rgb graded; a: samples accumulated) and
    // its pixels' linear view depth, read by the next frame's resolve
    {Resource::History, "history", gpu::kTexHistory, Storage::Session, Format::Rgba16f,
     Extent::Output},
    {Resource::HistoryDepth, "history_depth", gpu::kTexHistoryDepth, Storage::Session, Format::R16f,
     Extent::Output},
    // this frame's: the next frame's history
    {Resource::Resolved, "resolved", gpu::kTexInput, Storage::Session, Format::Rgba16f,
     Extent::Output},
    {Resource::ResolvedDepth, "resolved_depth", gpu::kTexHistoryDepth, Storage::Session,
     Format::R16f, Extent::Output},
}};

constexpr const ResourceInfo& resourceInfo(Resource r) {
    return kResources[static_cast<std::size_t>(r)];
}
/// The texture unit a resource is read from, or -1 for buffers.
constexpr int textureUnit(Resource r) {
    return resourceInfo(r).unit;
}

/// A set of resources (bit i: Resource i).
class Resources {
public:
    constexpr Resources() = default;
    constexpr Resources(std::initializer_list<Resource> list) {
        for (Resource r : list) mBits |= bit(r);
    }
    constexpr bool has(Resource r) const { return (mBits & bit(r)) != 0; }
    constexpr void add(Resource r) { mBits |= bit(r); }
    constexpr void add(Resources o) { mBits |= o.mBits; }
    constexpr Resources without(Resources o) const {
        Resources r;
        r.mBits = mBits & ~o.mBits;
        return r;
    }
    constexpr bool intersects(Resources o) const { return (mBits & o.mBits) != 0; }
    constexpr bool any() const { return mBits != 0; }
    constexpr int count() const { return std::popcount(mBits); }
    /// The lowest resource in the set (the set must not be empty).
    constexpr Resource first() const { return Resource(std::countr_zero(mBits)); }
    constexpr bool operator==(const Resources&) const = default;

private:
    static constexpr std::uint64_t bit(Resource r) { return std::uint64_t{1} << static_cast<unsigned>(r); }
    std::uint64_t mBits = 0;
};
static_assert(kResourceCount <= 64);

/// The resource that holds a stage's buffer: the one named after it.
constexpr Resource stageResource(core::Stage s) {
    for (const ResourceInfo& r : kResources)
        if (r.name == core::stageName(s)) return r.id;
    return Resource::Final;
}

enum class PassId : std::uint8_t {
    GBuffer,
    ShadowMoments,
    SkyVisibility,
    Shadow,
    SkyOcclusion,
    SkyOcclusionUp,
    Diffuse,
    Specular,
    Reflection,
    LightCull,
    Composite,
    SsaoRaw,
    Ssao,
    PostGrade,
    Temporal,
    Final,
    View,
    Jpeg,
    Nv12,
};
inline constexpr std::size_t kPassCount = 19;

/// What a frame's rows need to know to decide what runs and how its writes are ordered.
struct FrameFacts {
    bool computePasses = true;   ///< screen passes as compute (else fragment) shaders
    bool computeRaster = false;  ///< the G-buffer and shadow map through the compute rasteriser
    bool skyOcclusion = true;    ///< quality.sky_occlusion
    int skyOcclusionScale = 1;   ///< the scale it is traced at (1 when off)
    bool temporal = false;       ///< quality.temporal = taa
};

/// How a pass's writes reach the passes after it.
enum class PassWrites : std::uint8_t {
    Coherent,       ///< through the raster units into a framebuffer: later commands see them
    Incoherent,     ///< image or storage-buffer stores of a dispatch: a barrier before a reader
    BehindBarrier,  ///< a compute pass that ends with a barrier of its own (gl::dispatch)
};

/// How a row's pass writes, per frame.
enum class WriteKind : std::uint8_t {
    Screen,       ///< image stores as a compute shader, a framebuffer as a fragment shader
    RasterPath,   ///< a framebuffer through the raster units, or the compute rasteriser's
                  ///< resolve, which ends with its own barrier
    Framebuffer,  ///< always through the raster units
    OwnBarrier,   ///< dispatches that end with a barrier of their own
    Stores,       ///< a compute shader's image stores (a barrier before a reader)
};

/// When a frame runs a row.
enum class Phase : std::uint8_t {
    Frame,   ///< in the frame, if the asked stages need what it writes
    Output,  ///< per stage read back, after the frame (the view and the encoders)
};

/// When a row needing to run this frame may still be left out.
enum class Skip : std::uint8_t {
    Never,
    SkyOcclusionOff,  ///< nothing reads its writes with sky occlusion off
    SkyNotUpsampled,  ///< sky occlusion traced at every pixel: the traced texture is the result
    TemporalOff,      ///< no temporal accumulation: the graded frame is the resolved one
};

/// Which pass class records a row (Pipeline makes one per row).
enum class Recorder : std::uint8_t {
    Screen,  ///< a ScreenPass of `shader`: `vec4 shade(ivec2)` into its one pooled write
    GBuffer,
    ShadowMoments,
    SkyVisibility,
    LightCull,
    View,
    Jpeg,
    Nv12,
    Temporal,
};

struct PassInfo {
    PassId id = PassId::GBuffer;
    /// The pass's name in timings, headers and metrics: the stage's name where it writes one.
    std::string_view name = {};
    /// The GLSL file it runs (screen passes: the `shade()` body; empty: several programs).
    std::string_view shader = {};
    Resources reads = {};
    Resources writes = {};
    Recorder recorder = Recorder::Screen;
    WriteKind writeKind = WriteKind::Screen;
    Phase phase = Phase::Frame;
    Skip skip = Skip::Never;
    /// Skipped, its one write is this resource instead (an alias); itself: no alias.
    Resource skippedAlias = Resource::Final;
    bool hasSkippedAlias = false;
    /// Its writes depend on less than the camera (the pass says on what): a frame whose
    /// inputs to it are unchanged reuses them instead of running it.
    bool reusable = false;
};

// One row per pass, in the order they run. A pass's reads are written by rows above it.
inline constexpr std::array<PassInfo, kPassCount> kPasses = {{
    {.id = PassId::GBuffer,
     .name = "gbuffer",
     .writes = {Resource::Depth, Resource::Normals, Resource::Albedo, Resource::Emissive},
     .recorder = Recorder::GBuffer,
     .writeKind = WriteKind::RasterPath},
    // Depends on the scene, the light, the map size and the filter, not on the camera.
    {.id = PassId::ShadowMoments,
     .name = "shadow_moments",
     .writes = {Resource::ShadowMoments},
     .recorder = Recorder::ShadowMoments,
     .writeKind = WriteKind::RasterPath,
     .reusable = true},
    // Depends on the scene and the direction set alone.
    {.id = PassId::SkyVisibility,
     .name = "sky_visibility",
     .writes = {Resource::SkyVisibility},
     .recorder = Recorder::SkyVisibility,
     .writeKind = WriteKind::Framebuffer,
     .skip = Skip::SkyOcclusionOff,
     .reusable = true},
    {.id = PassId::Shadow,
     .name = "shadow",
     .shader = "shadow.glsl",
     .reads = {Resource::Depth, Resource::Normals, Resource::ShadowMoments},
     .writes = {Resource::Shadow}},
    {.id = PassId::SkyOcclusion,
     .name = "sky_occlusion",
     .shader = "sky_occlusion.glsl",
     .reads = {Resource::Depth, Resource::Normals, Resource::SkyVisibility},
     .writes = {Resource::SkyOcclusionRaw}},
    {.id = PassId::SkyOcclusionUp,
     .name = "sky_occlusion_up",
     .shader = "sky_occlusion_up.glsl",
     .reads = {Resource::Depth, Resource::Normals, Resource::SkyOcclusionRaw},
     .writes = {Resource::SkyOcclusion},
     .skip = Skip::SkyNotUpsampled,
     .skippedAlias = Resource::SkyOcclusionRaw,
     .hasSkippedAlias = true},
    {.id = PassId::Diffuse,
     .name = "diffuse",
     .shader = "diffuse.glsl",
     .reads = {Resource::Depth, Resource::Normals, Resource::Albedo, Resource::Irradiance,
               Resource::SkyOcclusion},
     .writes = {Resource::Diffuse}},
    {.id = PassId::Specular,
     .name = "specular",
     .shader = "specular.glsl",
     .reads = {Resource::Depth, Resource::Normals, Resource::Albedo, Resource::Shadow},
     .writes = {Resource::Specular}},
    {.id = PassId::Reflection,
     .name = "reflection",
     .shader = "reflection.glsl",
     .reads = {Resource::Depth, Resource::Normals, Resource::Albedo, Resource::Sky,
               Resource::SkyOcclusion, Resource::EnvBrdf},
     .writes = {Resource::Reflection}},
    {.id = PassId::LightCull,
     .name = "light_cull",
     .shader = "light_cull.comp",
     .reads = {Resource::Depth},
     .writes = {Resource::LightTiles},
     .recorder = Recorder::LightCull,
     .writeKind = WriteKind::OwnBarrier},
    {.id = PassId::Composite,
     .name = "composite",
     .shader = "composite.glsl",
     .reads = {Resource::Depth, Resource::Normals, Resource::Albedo, Resource::Emissive,
               Resource::Shadow, Resource::Diffuse, Resource::Specular, Resource::Reflection,
               Resource::LightTiles, Resource::SkyBackground},
     .writes = {Resource::Composite}},
    {.id = PassId::SsaoRaw,
     .name = "ssao_raw",
     .shader = "ssao.glsl",
     .reads = {Resource::Depth, Resource::Normals, Resource::Noise},
     .writes = {Resource::SsaoRaw}},
    {.id = PassId::Ssao,
     .name = "ssao",
     .shader = "ssao_blur.glsl",
     .reads = {Resource::Depth, Resource::SsaoRaw},
     .writes = {Resource::Ssao}},
    {.id = PassId::PostGrade,
     .name = "post_grade",
     .shader = "post_grade.glsl",
     .reads = {Resource::Depth, Resource::Emissive, Resource::Composite, Resource::Diffuse,
               Resource::Reflection, Resource::Ssao},
     .writes = {Resource::Graded}},
    // Resolves the jittered graded frame against the session's history: reprojected from
    // depth and both frames' view-projections, rejected where disoccluded or invalid, clipped to
    // the current neighbourhood; writes the asked size (upscaling from render_scale).
    {.id = PassId::Temporal,
     .name = "temporal",
     .shader = "temporal.comp",
     .reads = {Resource::Depth, Resource::Graded, Resource::History, Resource::HistoryDepth},
     .writes = {Resource::Resolved, Resource::ResolvedDepth},
     .recorder = Recorder::Temporal,
     .writeKind = WriteKind::Stores,
     .skip = Skip::TemporalOff,
     .skippedAlias = Resource::Graded,
     .hasSkippedAlias = true},
    {.id = PassId::Final,
     .name = "final",
     .shader = "post_edge.glsl",
     .reads = {Resource::Resolved},
     .writes = {Resource::Final}},
    // The 8-bit, top-down display view of a stage other than the final (the stage's buffer is
    // what it is shown; the depth tells sky from surface).
    {.id = PassId::View,
     .name = "view",
     .shader = "view.glsl",
     .reads = {Resource::Depth, Resource::Shown},
     .writes = {Resource::View},
     .recorder = Recorder::View,
     .phase = Phase::Output},
    // The GPU JPEG encoder's dispatches (renderer/jpeg), each behind its own barrier.
    {.id = PassId::Jpeg,
     .name = "jpeg",
     .reads = {Resource::Shown},
     .writes = {Resource::JpegStream},
     .recorder = Recorder::Jpeg,
     .writeKind = WriteKind::OwnBarrier,
     .phase = Phase::Output},
    {.id = PassId::Nv12,
     .name = "nv12",
     .shader = "nv12.comp",
     .reads = {Resource::Shown},
     .writes = {Resource::Nv12},
     .recorder = Recorder::Nv12,
     .writeKind = WriteKind::OwnBarrier,
     .phase = Phase::Output},
}};

constexpr const PassInfo& passInfo(PassId id) {
    return kPasses[static_cast<std::size_t>(id)];
}

using StageSet = std::bitset<core::kStageCount>;
using PassSet = std::bitset<kPassCount>;

/// Whether a row that the frame needs is left out this frame (its Skip rule).
constexpr bool skipped(const PassInfo& p, const FrameFacts& f) {
    switch (p.skip) {
        case Skip::Never:
            return false;
        case Skip::SkyOcclusionOff:
            return !f.skyOcclusion;
        case Skip::SkyNotUpsampled:
            return f.skyOcclusionScale <= 1;
        case Skip::TemporalOff:
            return !f.temporal;
    }
    return false;
}

/// How a row's writes reach the passes after it this frame.
constexpr PassWrites passWrites(const PassInfo& p, const FrameFacts& f) {
    switch (p.writeKind) {
        case WriteKind::Screen:
            return f.computePasses ? PassWrites::Incoherent : PassWrites::Coherent;
        case WriteKind::RasterPath:
            return f.computeRaster ? PassWrites::BehindBarrier : PassWrites::Coherent;
        case WriteKind::Framebuffer:
            return PassWrites::Coherent;
        case WriteKind::OwnBarrier:
            return PassWrites::BehindBarrier;
        case WriteKind::Stores:
            return PassWrites::Incoherent;
    }
    return PassWrites::Incoherent;
}

/// What a frame's passes leave unread. With sky occlusion on, the sky's light reaching the
/// diffuse and reflection stages is already occluded by the scene (sky_occlusion.glsl), so
/// post_grade does not darken it again by SSAO (the same occlusion counted twice: measured in
/// docs/accuracy.md, "Sky occlusion and SSAO"); SSAO then runs only when its stage is asked for.
constexpr Resources unreadWith(bool skyOcclusion) {
    return skyOcclusion ? Resources{Resource::Ssao} : Resources{};
}

/// The frame rows that must run for the given stages: each stage's writer, then, walking the
/// table backwards, the writer of everything a needed pass reads (less what the frame leaves
/// unread). Output rows run per stage read back, not here.
constexpr PassSet passesFor(StageSet wanted, Resources unread = {}) {
    Resources need;
    for (std::size_t s = 0; s < core::kStageCount; ++s)
        if (wanted[s]) need.add(stageResource(static_cast<core::Stage>(s)));
    PassSet run;
    for (std::size_t i = kPassCount; i-- > 0;) {
        const PassInfo& p = kPasses[i];
        if (p.phase != Phase::Frame || !p.writes.intersects(need)) continue;
        run.set(i);
        need.add(p.reads.without(unread));
    }
    return run;
}

/// The stages whose buffers the passes for `wanted` write (wanted plus what it is computed from).
constexpr StageSet withDependencies(StageSet wanted, Resources unread = {}) {
    const PassSet run = passesFor(wanted, unread);
    StageSet out;
    for (std::size_t s = 0; s < core::kStageCount; ++s)
        for (std::size_t i = 0; i < kPassCount; ++i)
            if (run[i] && kPasses[i].writes.has(stageResource(static_cast<core::Stage>(s))))
                out.set(s);
    return out;
}

/// Where a frame needs a memory barrier between its passes: before a pass that reads or
/// overwrites what a dispatch stored since the last barrier, or overwrites what one read since.
/// Resources are compared as the GPU objects the caller says they are this frame (`objectOf`:
/// Resource -> const void*), so an alias (the sky occlusion at scale 1 is the traced texture)
/// counts as the object it aliases.
class BarrierTracker {
public:
    template <class ObjectOf>
    bool needed(const PassInfo& pass, ObjectOf objectOf) const {
        return among(pass.reads, mWritten, objectOf) || among(pass.writes, mWritten, objectOf) ||
               among(pass.writes, mRead, objectOf);
    }
    void barrier() {
        mWritten.clear();
        mRead.clear();
    }
    /// After `pass` ran: what it read, and what it wrote unless its writes need no barrier. A
    /// pass behind its own barrier leaves nothing pending.
    template <class ObjectOf>
    void ran(const PassInfo& pass, PassWrites writes, ObjectOf objectOf) {
        if (writes == PassWrites::BehindBarrier) return barrier();
        note(pass.reads, mRead, objectOf);
        if (writes == PassWrites::Incoherent) note(pass.writes, mWritten, objectOf);
    }
    /// Writes not yet behind a barrier (what reads the frame's results needs one for).
    bool pending() const { return !mWritten.empty(); }

private:
    template <class ObjectOf>
    static bool among(Resources rs, const std::vector<const void*>& set, ObjectOf objectOf) {
        for (std::size_t i = 0; i < kResourceCount; ++i)
            if (rs.has(Resource(i)))
                for (const void* o : set)
                    if (o == objectOf(Resource(i))) return true;
        return false;
    }
    template <class ObjectOf>
    static void note(Resources rs, std::vector<const void*>& set, ObjectOf objectOf) {
        for (std::size_t i = 0; i < kResourceCount; ++i)
            if (rs.has(Resource(i))) set.push_back(objectOf(Resource(i)));
    }
    std::vector<const void*> mWritten, mRead;  ///< since the last barrier
};

}  // namespace bodhi::render
