#pragma once
// The frame as a table: every pass, in the order it runs, with what it reads, what it writes and
// the shader it runs. The passes a request needs and the textures each one binds are derived from
// this table alone (Pipeline), and a test checks each row against the samplers its shader really
// uses, so a pass cannot read something it does not declare. GL-free: unit-tested without a GPU.
#include <array>
#include <bitset>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "protocol/Stage.h"
#include "renderer/shaders/Shared.h"

namespace bodhi::render {

/// What passes read and write: the ten stages' buffers, the targets between them, and the five
/// inputs no pass writes (the sky cube, the sky's irradiance map, the SSAO rotation noise, the
/// lat-long sky the background is drawn from and the environment BRDF table).
/// SkyVisibility (depth maps from the sky's directions), SkyOcclusionRaw (the share of the sky's
/// light that reaches a pixel, at one pixel in quality.sky_occlusion_scale² ) and SkyOcclusion
/// (the same for every pixel, upsampled by depth and normal) are sky occlusion's, between the
/// G-buffer and the stages that light with the sky.
enum class Resource : std::uint8_t {
    Depth,
    Normals,
    Albedo,  ///< G-buffer rgb base colour, a metallic and F0 (encodeSpecular): no stage of its own
    Emissive,  ///< G-buffer rgb emission, a material occlusion (written for scenes that have them)
    ShadowMoments,
    Shadow,
    Diffuse,
    Specular,
    Reflection,
    LightTiles,  ///< the point lights and each tile's list (storage buffers)
    Composite,
    SsaoRaw,  ///< occlusion before the depth-aware blur
    Ssao,
    Graded,  ///< exposed, tone-mapped and graded colour before the edge blur
    Final,
    Sky,
    Irradiance,
    Noise,
    SkyVisibility,
    SkyOcclusionRaw,
    SkyOcclusion,
    SkyBackground,  ///< the lat-long sky (an input: the background behind geometry)
    EnvBrdf,        ///< the split-sum environment BRDF table (an input, made once)
};
inline constexpr std::size_t kResourceCount = 23;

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
    constexpr bool any() const { return mBits != 0; }
    constexpr bool operator==(const Resources&) const = default;

private:
    static constexpr std::uint32_t bit(Resource r) { return 1u << static_cast<unsigned>(r); }
    std::uint32_t mBits = 0;
};

/// The texture unit a resource is read from (Shared.h), or -1 for the light buffers, which the
/// light-culling pass binds as storage. The intermediate targets that only a pass's generic
/// input reads (SsaoRaw, SkyOcclusionRaw, Graded) use kTexInput.
constexpr int textureUnit(Resource r) {
    switch (r) {
        case Resource::Depth:
            return gpu::kTexDepth;
        case Resource::Normals:
            return gpu::kTexNormals;
        case Resource::Albedo:
            return gpu::kTexAlbedo;
        case Resource::Emissive:
            return gpu::kTexEmissive;
        case Resource::ShadowMoments:
            return gpu::kTexShadowMoments;
        case Resource::Shadow:
            return gpu::kTexShadow;
        case Resource::Diffuse:
            return gpu::kTexDiffuse;
        case Resource::Specular:
            return gpu::kTexSpecular;
        case Resource::Reflection:
            return gpu::kTexReflection;
        case Resource::LightTiles:
            return -1;
        case Resource::Composite:
            return gpu::kTexComposite;
        case Resource::SsaoRaw:
            return gpu::kTexInput;
        case Resource::Ssao:
            return gpu::kTexSsao;
        case Resource::Graded:
            return gpu::kTexInput;
        case Resource::Final:
            return gpu::kTexInput;
        case Resource::Sky:
            return gpu::kTexSky;
        case Resource::Irradiance:
            return gpu::kTexIrradiance;
        case Resource::Noise:
            return gpu::kTexNoise;
        case Resource::SkyVisibility:
            return gpu::kTexSkyVisibility;
        case Resource::SkyOcclusionRaw:
            return gpu::kTexInput;
        case Resource::SkyOcclusion:
            return gpu::kTexSkyOcclusion;
        case Resource::SkyBackground:
            return gpu::kTexSkyBackground;
        case Resource::EnvBrdf:
            return gpu::kTexEnvBrdf;
    }
    return -1;
}

/// The resource that holds a stage's buffer.
constexpr Resource stageResource(protocol::Stage s) {
    using protocol::Stage;
    switch (s) {
        case Stage::Depth:
            return Resource::Depth;
        case Stage::Normals:
            return Resource::Normals;
        case Stage::ShadowMoments:
            return Resource::ShadowMoments;
        case Stage::Shadow:
            return Resource::Shadow;
        case Stage::Diffuse:
            return Resource::Diffuse;
        case Stage::Specular:
            return Resource::Specular;
        case Stage::Reflection:
            return Resource::Reflection;
        case Stage::Composite:
            return Resource::Composite;
        case Stage::Ssao:
            return Resource::Ssao;
        case Stage::Final:
            return Resource::Final;
    }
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
    Final,
};
inline constexpr std::size_t kPassCount = 15;

struct PassInfo {
    PassId id;
    /// The pass's name in timings, headers and metrics: the stage's name where it writes one.
    std::string_view name;
    /// The GLSL file it runs (screen passes: the `shade()` body; empty: several programs).
    std::string_view shader;
    Resources reads;
    Resources writes;
};

// One row per pass, in the order they run. A pass's reads are written by rows above it.
inline constexpr std::array<PassInfo, kPassCount> kPasses = {{
    {PassId::GBuffer,
     "gbuffer",
     "",
     {},
     {Resource::Depth, Resource::Normals, Resource::Albedo, Resource::Emissive}},
    {PassId::ShadowMoments, "shadow_moments", "", {}, {Resource::ShadowMoments}},
    {PassId::SkyVisibility, "sky_visibility", "", {}, {Resource::SkyVisibility}},
    {PassId::Shadow,
     "shadow",
     "shadow.glsl",
     {Resource::Depth, Resource::Normals, Resource::ShadowMoments},
     {Resource::Shadow}},
    {PassId::SkyOcclusion,
     "sky_occlusion",
     "sky_occlusion.glsl",
     {Resource::Depth, Resource::Normals, Resource::SkyVisibility},
     {Resource::SkyOcclusionRaw}},
    // Skipped at sky_occlusion_scale 1 or with sky occlusion off: SkyOcclusion is then
    // SkyOcclusionRaw (Pipeline).
    {PassId::SkyOcclusionUp,
     "sky_occlusion_up",
     "sky_occlusion_up.glsl",
     {Resource::Depth, Resource::Normals, Resource::SkyOcclusionRaw},
     {Resource::SkyOcclusion}},
    {PassId::Diffuse,
     "diffuse",
     "diffuse.glsl",
     {Resource::Depth, Resource::Normals, Resource::Albedo, Resource::Irradiance,
      Resource::SkyOcclusion},
     {Resource::Diffuse}},
    {PassId::Specular,
     "specular",
     "specular.glsl",
     {Resource::Depth, Resource::Normals, Resource::Albedo, Resource::Shadow},
     {Resource::Specular}},
    {PassId::Reflection,
     "reflection",
     "reflection.glsl",
     {Resource::Depth, Resource::Normals, Resource::Albedo, Resource::Sky, Resource::SkyOcclusion,
      Resource::EnvBrdf},
     {Resource::Reflection}},
    {PassId::LightCull, "light_cull", "light_cull.comp", {Resource::Depth}, {Resource::LightTiles}},
    {PassId::Composite,
     "composite",
     "composite.glsl",
     {Resource::Depth, Resource::Normals, Resource::Albedo, Resource::Emissive, Resource::Shadow,
      Resource::Diffuse, Resource::Specular, Resource::Reflection, Resource::LightTiles,
      Resource::SkyBackground},
     {Resource::Composite}},
    {PassId::SsaoRaw,
     "ssao_raw",
     "ssao.glsl",
     {Resource::Depth, Resource::Normals, Resource::Noise},
     {Resource::SsaoRaw}},
    {PassId::Ssao,
     "ssao",
     "ssao_blur.glsl",
     {Resource::Depth, Resource::SsaoRaw},
     {Resource::Ssao}},
    {PassId::PostGrade,
     "post_grade",
     "post_grade.glsl",
     {Resource::Depth, Resource::Emissive, Resource::Composite, Resource::Diffuse,
      Resource::Reflection, Resource::Ssao},
     {Resource::Graded}},
    {PassId::Final,
     "final",
     "post_edge.glsl",
     {Resource::Graded},
     {Resource::Final}},
}};

constexpr const PassInfo& passInfo(PassId id) {
    return kPasses[static_cast<std::size_t>(id)];
}

using StageSet = std::bitset<protocol::kStageCount>;
using PassSet = std::bitset<kPassCount>;

/// What a frame's passes leave unread. With sky occlusion on, the sky's light reaching the
/// diffuse and reflection stages is already occluded by the scene (sky_occlusion.glsl), so
/// post_grade does not darken it again by SSAO (the same occlusion counted twice: measured in
/// docs/accuracy.md, "Sky occlusion and SSAO"); SSAO then runs only when its stage is asked for.
constexpr Resources unreadWith(bool skyOcclusion) {
    return skyOcclusion ? Resources{Resource::Ssao} : Resources{};
}

/// The passes that must run for the given stages: each stage's writer, then, walking the table
/// backwards, the writer of everything a needed pass reads (less what the frame leaves unread).
constexpr PassSet passesFor(StageSet wanted, Resources unread = {}) {
    Resources need;
    for (std::size_t s = 0; s < protocol::kStageCount; ++s)
        if (wanted[s]) need.add(stageResource(static_cast<protocol::Stage>(s)));
    PassSet run;
    for (std::size_t i = kPassCount; i-- > 0;) {
        const PassInfo& p = kPasses[i];
        bool writesNeeded = false;
        for (std::size_t r = 0; r < kResourceCount; ++r)
            writesNeeded |= p.writes.has(Resource(r)) && need.has(Resource(r));
        if (!writesNeeded) continue;
        run.set(i);
        need.add(p.reads.without(unread));
    }
    return run;
}

/// The stages whose buffers the passes for `wanted` write (wanted plus what it is computed from).
constexpr StageSet withDependencies(StageSet wanted, Resources unread = {}) {
    const PassSet run = passesFor(wanted, unread);
    StageSet out;
    for (std::size_t s = 0; s < protocol::kStageCount; ++s)
        for (std::size_t i = 0; i < kPassCount; ++i)
            if (run[i] && kPasses[i].writes.has(stageResource(static_cast<protocol::Stage>(s))))
                out.set(s);
    return out;
}

/// How a pass's writes reach the passes after it.
enum class PassWrites : std::uint8_t {
    Coherent,       ///< through the raster units into a framebuffer: later commands see them
    Incoherent,     ///< image or storage-buffer stores of a dispatch: a barrier before a reader
    BehindBarrier,  ///< a compute pass that ends with a barrier of its own (gl::dispatch)
};

/// The one place that says it, per pass and frame: the compute G-buffer and shadow moments end
/// with their resolve's gl::dispatch barrier, the light cull with its own; the raster-unit draws
/// (hardware G-buffer and moments, the sky maps) write framebuffers; screen passes store images
/// when they run as compute shaders and draw framebuffers as fragment shaders.
constexpr PassWrites passWrites(PassId id, bool computePasses, bool computeRaster) {
    switch (id) {
        case PassId::GBuffer:
        case PassId::ShadowMoments:
            return computeRaster ? PassWrites::BehindBarrier : PassWrites::Coherent;
        case PassId::SkyVisibility:
            return PassWrites::Coherent;
        case PassId::LightCull:
            return PassWrites::BehindBarrier;
        default:
            return computePasses ? PassWrites::Incoherent : PassWrites::Coherent;
    }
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
