// Shared by C++ and GLSL: bindings, limits and the std140 layout of the per-frame uniform block.
// Compiled as C++ (glm types) by the renderer and prepended verbatim to every shader, so a binding
// or struct layout exists exactly once. Keep to vec4/mat4/ivec4 members: std140 then matches C++.
#ifdef __cplusplus
#pragma once
#include <cstddef>
#include <cstdint>
#include <glm/glm.hpp>
namespace bodhi::gpu {
using vec2 = glm::vec2;
using vec3 = glm::vec3;
using vec4 = glm::vec4;
using ivec4 = glm::ivec4;
using mat4 = glm::mat4;
using uint = std::uint32_t;
#define BODHI_CONST(type, name, value) inline constexpr type name = value;
#else
#define BODHI_CONST(type, name, value) const type name = value;
#endif

// Texture units (sampler bindings).
BODHI_CONST(int, kTexDepth, 0)
BODHI_CONST(int, kTexNormals, 1)
BODHI_CONST(int, kTexAlbedo, 2)
BODHI_CONST(int, kTexShadowMoments, 3)
BODHI_CONST(int, kTexShadow, 4)
BODHI_CONST(int, kTexSky, 5)
BODHI_CONST(int, kTexSsao, 6)
BODHI_CONST(int, kTexDiffuse, 7)
BODHI_CONST(int, kTexSpecular, 8)
BODHI_CONST(int, kTexReflection, 9)
BODHI_CONST(int, kTexComposite, 10)
BODHI_CONST(int, kTexNoise, 11)
BODHI_CONST(int, kTexMatAlbedo, 12)
BODHI_CONST(int, kTexMatNormal, 13)
BODHI_CONST(int, kTexMatHeight, 14)
BODHI_CONST(int, kTexInput, 15)  // generic input of post/view passes
// glTF metallic-roughness textures (unit numbers past 15 are fine: no shader samples more than
// 16 at once) and the G-buffer's emissive/occlusion target.
BODHI_CONST(int, kTexMatMetalRough, 16)
BODHI_CONST(int, kTexMatOcclusion, 17)
BODHI_CONST(int, kTexMatEmissive, 18)
BODHI_CONST(int, kTexEmissive, 19)
BODHI_CONST(int, kTexIrradiance, 20)  // the sky's irradiance map (the diffuse stage's ambient)
// Sky occlusion (renderer/passes/SkyVisibilityPass.h): the depth maps seen from each sky
// direction (a 2D array, depth comparison on) and the per-pixel occlusion of the sky's light.
BODHI_CONST(int, kTexSkyVisibility, 21)
BODHI_CONST(int, kTexSkyOcclusion, 22)
BODHI_CONST(int, kTexSkyBackground, 23)  // the lat-long sky itself (what is seen behind geometry)
BODHI_CONST(int, kTexEnvBrdf, 24)        // the split-sum environment BRDF table (EnvBrdf.h)
BODHI_CONST(int, kEnvBrdfSize, 32)       // its texels along N.V and along roughness
// Temporal accumulation (renderer/passes/TemporalPass.h): the session's history of the resolved
// colour (rgb graded, a: samples accumulated) and of each pixel's linear view depth.
BODHI_CONST(int, kTexHistory, 25)
BODHI_CONST(int, kTexHistoryDepth, 26)

// The sky's irradiance map (scene::IrradianceMap): E(n) at a latitude-longitude grid of normals,
// kIrradianceMapColumns longitudes (the texture repeats the first as an extra last column, so
// bilinear filtering never wraps) by kIrradianceMapRows latitudes from pole to pole (the first and
// last rows lie on the poles, so normals near the zenith interpolate rather than clamp).
BODHI_CONST(int, kIrradianceMapColumns, 64)
BODHI_CONST(int, kIrradianceMapRows, 33)

// Image, uniform and storage buffer bindings.
BODHI_CONST(int, kImgOut, 0)
BODHI_CONST(int, kUboFrame, 0)
BODHI_CONST(int, kUboMaterial, 1)
BODHI_CONST(int, kSsboLights, 0)
BODHI_CONST(int, kSsboTiles, 1)
// Compute rasteriser (renderer/passes/ComputeRaster.*): the scene's buffers read as storage,
// the visibility/depth target, the list of triangles too large for one thread, material ids.
BODHI_CONST(int, kSsboVertices, 2)
BODHI_CONST(int, kSsboIndices, 3)
BODHI_CONST(int, kSsboVis, 4)
BODHI_CONST(int, kSsboBigTris, 5)
BODHI_CONST(int, kSsboTriMaterial, 6)
BODHI_CONST(int, kSsboColors, 7)  // COLOR_0 per vertex, RGBA16 unorm (two uints)
BODHI_CONST(int, kUboRaster, 2)
BODHI_CONST(int, kUboSkyOcclusion, 4)  // SkyOcclusionUniforms
BODHI_CONST(int, kUboTemporal, 5)      // TemporalUniforms
BODHI_CONST(int, kImgOutDepth, 5)      // the temporal resolve's second output
// Resolve outputs (image units).
BODHI_CONST(int, kImgDepth, 1)
BODHI_CONST(int, kImgNormals, 2)
BODHI_CONST(int, kImgAlbedo, 3)
BODHI_CONST(int, kImgEmissive, 4)
// GPU JPEG encoder (renderer/jpeg/): quantised coefficients, Huffman/zig-zag tables, per-interval
// scratch, interval sizes (then offsets), the host-visible output, and its parameter block. The
// storage bindings are shared with the compute raster (GL guarantees only 8): each pass binds
// its buffers right before it dispatches, so neither sees the other's.
BODHI_CONST(int, kSsboJpegStuff, 1)  // per block: (bytes it owns << 16) | how many are 0xFF
BODHI_CONST(int, kSsboJpegCoef, 2)
BODHI_CONST(int, kSsboJpegTables, 3)
BODHI_CONST(int, kSsboJpegScratch, 4)
BODHI_CONST(int, kSsboJpegSizes, 5)
BODHI_CONST(int, kSsboJpegOut, 6)
BODHI_CONST(int, kSsboJpegCodes, 7)  // per block: its code's bit count, then its words
BODHI_CONST(int, kUboJpeg, 3)
// The NV12 pass (renderer/video/): its host-visible output, bound like the JPEG encoder's.
BODHI_CONST(int, kSsboNv12Out, 6)

// Vertex attribute locations.
BODHI_CONST(int, kAttrPosition, 0)
BODHI_CONST(int, kAttrNormal, 1)
BODHI_CONST(int, kAttrUv, 2)
BODHI_CONST(int, kAttrTangent, 3)
BODHI_CONST(int, kAttrColor, 4)

// Material alpha modes (MaterialUniforms::alpha.x), as glTF's alphaMode.
BODHI_CONST(int, kAlphaOpaque, 0)
BODHI_CONST(int, kAlphaMask, 1)
BODHI_CONST(int, kAlphaBlend, 2)
// glTF's dielectric reflectance at normal incidence: the F0 a metallic pixel's non-metal part has.
BODHI_CONST(float, kDielectricF0, 0.04)

// Compute tiling. Light culling works on kTileSize² pixel tiles.
BODHI_CONST(int, kGroupSize, 8)
BODHI_CONST(int, kTileSize, 16)
BODHI_CONST(int, kMaxLightsPerTile, 255)
BODHI_CONST(int, kMaxPoissonTaps, 32)
BODHI_CONST(int, kMaxSsaoSamples, 64)
BODHI_CONST(int, kNoiseSize, 4)
// Sky occlusion: at most this many directions (one depth map each).
BODHI_CONST(int, kMaxSkyDirections, 64)
// Compute raster: a triangle whose pixel bounding box is at most kRasterSmallMax on each side is
// covered by one thread; larger ones go to a list that workgroups of kRasterTile² threads cover
// tile by tile, kRasterSlices workgroups per triangle.
BODHI_CONST(int, kRasterGroup, 64)
BODHI_CONST(int, kRasterSmallMax, 16)
BODHI_CONST(int, kRasterTile, 16)
BODHI_CONST(int, kRasterSlices, 16)
BODHI_CONST(int, kFloatsPerVertex, 12)  // scene::Vertex: position 3, normal 3, uv 2, tangent 4
// Raster modes (RasterUniforms::mode.x).
BODHI_CONST(int, kRasterVis64, 0)      // one pass: 64-bit atomicMin of depth << 32 | triangle id
BODHI_CONST(int, kRasterVisDepth, 1)   // portable pass 1: 32-bit atomicMin of the depth
BODHI_CONST(int, kRasterVisId, 2)      // portable pass 2: the id where the depth matches
BODHI_CONST(int, kRasterDepthOnly, 3)  // shadow map: depth alone
BODHI_CONST(uint, kVisEmpty, 0xFFFFFFFFu)

// GPU JPEG: 8x8 blocks per restart interval (4:2:0: 4 MCUs of 6 blocks, 4:4:4: 8 MCUs of 3); every
// interval costs ~2.5 bytes of RST marker and padding. Then the words of one block's longest
// code (DC 11 + 11 bits, 63 ACs of 16 + 10 bits: 1660 bits), the workgroup size of the passes
// that run an invocation per block, words of the output buffer before the entropy-coded bytes
// (word 0: their byte count) and threads of the one-group prefix sum.
BODHI_CONST(int, kJpegRestartBlocks, 24)
BODHI_CONST(int, kJpegBlockWords, 52)
// Workgroup of the passes that run an invocation per 8x8 block (Huffman, stuffing count, pack).
BODHI_CONST(int, kJpegBlockGroup, 64)
BODHI_CONST(int, kJpegOutHeaderWords, 4)
BODHI_CONST(int, kJpegScanThreads, 256)
BODHI_CONST(int, kJpegGatherGroup, 256)
// Sizes buffer layout: word 0 total bytes, words 1..3 the gather's indirect dispatch, then one
// word per interval (its byte count from the pack pass, its offset after the prefix sum).
BODHI_CONST(int, kJpegSizesHeaderWords, 4)

// Stage view modes for the 8-bit display view (view.glsl).
BODHI_CONST(int, kViewLinearDepth, 0)
BODHI_CONST(int, kViewNormals, 1)
BODHI_CONST(int, kViewMomentsMean, 2)
BODHI_CONST(int, kViewScalar, 3)
BODHI_CONST(int, kViewHdr, 4)

// fp16 limit: every HDR value is clamped to this before it is stored in an RGBA16F target.
BODHI_CONST(float, kHalfMax, 65504.0)

struct FrameUniforms {
    mat4 view;
    mat4 proj;
    mat4 viewProj;
    mat4 invViewProj;
    mat4 invProj;
    mat4 lightViewProj;  // world -> light clip (orthographic; footprint: quality.shadow_fit)
    mat4 lightView;      // world -> light view (for linear light depth)
    vec4 eyePos;         // xyz world
    vec4 sunDir;         // xyz: unit vector towards the sun; w: unused
    vec4 sunRadiance;    // rgb: colour * intensity (pre-exposed: linear, before exposure)
    vec4 sh[9];  // SH9 irradiance (rgb, convolution folded in): only the point lights' sky tint
    vec4 viewport;       // width, height, 1/width, 1/height (the render size)
    vec4 outputSize;     // the asked size: width, height, 1/width, 1/height
    // Scalars four to a 16-byte row (std140 packs consecutive scalars, as C++ does): each row
    // is checked by a static_assert below.
    float nearPlane, farPlane, exposure, skyIntensity;  // camera clip planes; exposure; sky gain
    float minVariance, bleedReduction;   // VSM: variance floor, light-bleeding reduction
    float poissonRadiusUv, poissonTaps;  // shadow filter radius (shadow-map uv), tap count
    float lightNear, lightInvRange;      // light-space linear depth: near, 1 / (far - near)
    float shadowTexel, parallaxFadeOn;   // shadow-map texel size in light units; quality.parallax_fade
    float ssaoRadius, ssaoSamples;       // view units (scene-scaled), sample count
    float ssaoBlurTaps, ssaoStrength;
    float edgeBlur, parallaxOn, parallaxScale, ssaoMethod;  // 0/1, 0/1, scale, 0 crytek 1 gtao
    int pointLightCount, tilesX, tilesY, maxLightsPerTile;
    // Shadow filter (ShadingMath.h): 0 VSM, 1 EVSM; EVSM's warp exponent; quality.supersample;
    // the render size over the asked size along each axis for temporal upscaling (else 1)
    // (viewport = the output size x it: the final and view passes write the output size); unused.
    float shadowFilter, evsmExponent, supersample, renderScale;
    // x: the scene has emissive or occlusion (the G-buffer's third target); y: the material
    // textures' LOD bias, log2 (kAccumulatedTextureLodBias on accumulated temporal frames, else 0)
    vec4 material;
    // x: the final pass's sharpening of the resolved frame (quality.temporal_sharpen with
    // temporal accumulation, else 0); yzw: unused.
    vec4 post;
    vec4 poisson[32];     // xy: Poisson disk taps in the unit disk
    vec4 ssaoKernel[64];  // xyz: hemisphere samples (z up), |s| <= 1
};

// Sky occlusion: the directions the sky's light is split into, each with an orthographic depth
// map of the scene seen from that side (skyMapCoord in ShadingMath.h) and the share of the sky's
// power nearest to it (scene::IrradianceIntegrator::directionPowers).
struct SkyOcclusionUniforms {
    vec4 centreRadius;  // the bounding sphere every map covers: xyz centre, w radius
    // x: directions in use; y: normal offset (scene units); z: depth bias (map units); w: on
    vec4 params;
    // x: the scale it is traced at (one traced pixel per x * x rendered; 1 when off)
    vec4 grid;
    vec4 dir[kMaxSkyDirections];        // xyz: unit direction towards the sky
    vec4 tangent[kMaxSkyDirections];    // xyz: the map's u axis (perpendicular to dir)
    vec4 bitangent[kMaxSkyDirections];  // xyz: the map's v axis
    vec4 power[kMaxSkyDirections];      // rgb: sky radiance x solid angle nearest dir
};

struct MaterialUniforms {
    vec4 baseColor;  // rgba linear base colour factor
    vec4 params;     // roughness, has albedo tex, has normal tex, has height tex
    vec4 params2;    // uv scale, height-to-roughness amount, dielectric F0, normal scale
    vec4 metal;      // metallic, has metallic-roughness tex, has occlusion tex, occlusion strength
    vec4 emissive;   // rgb emissive factor (x strength), w has emissive tex
    vec4 alpha;      // kAlpha* mode, cutoff, reads COLOR_0, perceptual roughness (1: square)
    // KHR_texture_transform per texture, as two rows of the 2x3 affine map applied to
    // (uv, 1): albedo, normal, metallic-roughness, occlusion, emissive.
    vec4 uvTransform[10];
};

// One compute-raster dispatch: whose view, into what size, and how depth is stored.
struct RasterUniforms {
    mat4 viewProj;     // world -> clip
    mat4 invViewProj;  // clip -> world (the alpha test's pixel rays)
    ivec4 target;   // width, height, triangle count of this dispatch, cull (0 none, 1 back faces)
    ivec4 mode;     // x: kRaster* mode, y: first triangle id of this dispatch, z: alpha-tested
    vec4 depthMap;  // stored depth = ndc z * x + y (window depth, or linear light depth)
};

// std140 block of the temporal resolve (TemporalPass). The jittered matrices are the frame
// block's; these are the frame's unjittered ones and the previous frame's.
struct TemporalUniforms {
    mat4 viewProj;      // this frame, unjittered
    mat4 prevViewProj;  // the frame the history was resolved for, unjittered
    vec4 jitter;        // xy: this frame's sample offset in render pixels; z: history valid (0/1)
    vec4 size;          // xy: the asked (output) size; zw: the render size
    // x: most samples a pixel's history counts; y: most samples it counts in a frame whose
    // lighting changed; z: lighting changed (0/1); w: unused
    vec4 params;
    // x: most samples a pixel moving y or more output pixels a frame keeps (fewer as it moves
    // faster, down to x at y); z, w: the current frame's reconstruction weight exp(-k d^2) of a
    // sample d output pixels away, k = z into a history and w without one
    vec4 motion;
    // The clip box's half-width in standard deviations of the current 3x3: x at rest, y for a
    // pixel moving motion.y output pixels a frame or more (between them, narrower the faster);
    // zw: unused
    vec4 clip;
};

// std140 parameter block of the JPEG passes.
struct JpegParams {
    ivec4 size;      // width, height, MCUs across, MCUs down
    ivec4 coding;    // MCUs per restart interval, interval count, scratch words per interval, MCUs
    ivec4 chroma;    // x: 1 for 4:4:4 (8x8 MCUs of Y, Cb, Cr), 0 for 4:2:0 (16x16: 4 Y, Cb, Cr)
    vec4 quant[32];  // 1 / divisor in natural order: luma [0, 64) then chroma [64, 128), 4 a vec4
};

struct PointLight {
    vec4 positionRadius;  // xyz world, w range
    vec4 color;           // rgb radiant intensity (already tinted by the environment), w the
                          // scene's light unit: the falloff takes distances in it
                          // (pointLightUnit, renderer/FrameSetup.h)
};

#ifdef __cplusplus
static_assert(sizeof(FrameUniforms) == 7 * 64 + 14 * 16 + 9 * 16 + 32 * 16 + 64 * 16,
              "FrameUniforms must match std140");
static_assert(sizeof(MaterialUniforms) == 16 * 16);
static_assert(sizeof(SkyOcclusionUniforms) == 3 * 16 + 4 * kMaxSkyDirections * 16);
static_assert(sizeof(PointLight) == 32);
static_assert(sizeof(RasterUniforms) == 2 * 64 + 3 * 16, "RasterUniforms must match std140");
static_assert(sizeof(JpegParams) == 3 * 16 + 32 * 16, "JpegParams must match std140");
static_assert(sizeof(TemporalUniforms) == 2 * 64 + 5 * 16, "TemporalUniforms must match std140");
}  // namespace bodhi::gpu
#endif
