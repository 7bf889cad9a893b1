// G-buffer resolve of the compute raster (GBufferPass, compute path), run once per material.
// Reads: the visibility buffer (triangle id per pixel), the scene's vertex, index and COLOR_0
// buffers, the per-triangle material ids, the material's block and textures. Writes: depth (R32F
// window depth), normals, albedo and (when the scene has it) emissive, exactly what the hardware
// path writes, for this material's pixels; the first material's dispatch also writes the empty
// (sky) pixels. The alpha test already ran in the rasteriser (vis_raster.comp).
//
// Attributes are reconstructed by intersecting the pixel's view ray with the triangle's plane:
// perspective-correct barycentrics whether or not a vertex lies behind the eye, and the rays
// through the next pixel right and up give the analytic UV derivatives for texture LOD.
#include "gbuffer_surface.glsl"
#include "vertex_fetch.glsl"

layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(std430, binding = kSsboVis) readonly buffer Vis { uvec2 vis[]; };  // x id, y depth
layout(std430, binding = kSsboTriMaterial) readonly buffer TriMaterial { uint triMaterial[]; };
layout(binding = kImgDepth, r32f) writeonly uniform image2D oDepth;
layout(binding = kImgNormals, rgba16f) writeonly uniform image2D oNormals;
layout(binding = kImgAlbedo, rgba16f) writeonly uniform image2D oAlbedo;
layout(binding = kImgEmissive, rgba16f) writeonly uniform image2D oEmissive;
uniform uint uMaterial;

// The relief shift of each of the group's pixels (kNoShift where the pixel holds no surface of
// this material), so that a pixel can take its shift's derivative from the neighbour across its
// 2x2 quad, as the hardware path's fine derivatives do.
const vec2 kNoShift = vec2(1e30);
shared vec2 gShift[kGroupSize * kGroupSize];

// The derivative of the relief shift along one axis from the neighbour across the quad (`self`
// at the even or odd position `odd`); none where the neighbour holds no surface of this material.
vec2 shiftDerivative(vec2 self, uint neighbour, bool odd) {
    vec2 other = gShift[neighbour];
    if (other.x == kNoShift.x) return vec2(0.0);
    return odd ? self - other : other - self;
}

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    bool inside = px.x < int(u.viewport.x) && px.y < int(u.viewport.y);
    bool emissiveTarget = u.material.x > 0.5;
    uint id = inside ? vis[uint(px.y) * uint(u.viewport.x) + uint(px.x)].x : kVisEmpty;
    if (inside && id == kVisEmpty && uMaterial == 0u) {
        imageStore(oDepth, px, vec4(1.0));
        imageStore(oNormals, px, vec4(0.0));
        imageStore(oAlbedo, px, vec4(0.0));
        if (emissiveTarget) imageStore(oEmissive, px, vec4(0.0));
    }
    bool mine = id != kVisEmpty && triMaterial[id] == uMaterial;

    // Defined for every invocation: those without a surface of this material still reach the
    // barrier below and read s.uv / s.duvdx there.
    SurfaceIn s = SurfaceIn(vec3(0.0), vec3(0.0, 0.0, 1.0), vec4(1.0, 0.0, 0.0, 1.0), vec2(0.0),
                            vec2(0.0), vec2(0.0), true, vec4(1.0));
    vec2 uv = vec2(0.0);
    if (mine) {
        uint i0 = idx[id * 3u], i1 = idx[id * 3u + 1u], i2 = idx[id * 3u + 2u];
        vec3 p0 = vtx3(i0, 0u);
        vec3 e1 = vtx3(i1, 0u) - p0, e2 = vtx3(i2, 0u) - p0;
        PixelAttribs a =
            pixelAttribs(id, vec2(px) + 0.5, u.viewport.xy, u.invViewProj, m.alpha.z > 0.5);
        vec3 w = vec3(1.0 - a.b.x - a.b.y, a.b.x, a.b.y);
        s.world = p0 + e1 * a.b.x + e2 * a.b.y;
        s.normal = vtx3(i0, 3u) * w.x + vtx3(i1, 3u) * w.y + vtx3(i2, 3u) * w.z;
        const uint k = uint(kFloatsPerVertex);
        uint t0 = i0 * k + 8u, t1 = i1 * k + 8u, t2 = i2 * k + 8u;
        s.tangent = vec4(vtx[t0], vtx[t0 + 1u], vtx[t0 + 2u], vtx[t0 + 3u]) * w.x +
                    vec4(vtx[t1], vtx[t1 + 1u], vtx[t1 + 2u], vtx[t1 + 3u]) * w.y +
                    vec4(vtx[t2], vtx[t2 + 1u], vtx[t2 + 2u], vtx[t2 + 3u]) * w.z;
        s.uv = a.uv;
        s.duvdx = a.duvdx;
        s.duvdy = a.duvdy;
        // Counter-clockwise as seen along the ray is the front, as glFrontFace(GL_CCW).
        s.front = dot(cross(e1, e2), a.dir) < 0.0;
        s.color = a.color;
        uv = surfaceUv(s);
    }
    vec2 lookDx = s.duvdx * m.params2.x, lookDy = s.duvdy * m.params2.x;
    if (surfaceHasRelief()) {  // uniform: every invocation of the dispatch takes this branch
        vec2 shift = uv - s.uv * m.params2.x;
        gShift[gl_LocalInvocationIndex] = mine ? shift : kNoShift;
        barrier();
        uvec2 l = gl_LocalInvocationID.xy;
        uint g = uint(kGroupSize);
        lookDx += shiftDerivative(shift, l.y * g + (l.x ^ 1u), (l.x & 1u) == 1u);
        lookDy += shiftDerivative(shift, (l.y ^ 1u) * g + l.x, (l.y & 1u) == 1u);
    }
    if (!mine) return;

    vec4 clip = u.viewProj * vec4(s.world, 1.0);
    float depth = clamp(clip.z / clip.w * 0.5 + 0.5, 0.0, 1.0);
    vec4 n, alb, em;
    shadeSurfaceAt(s, uv, lookDx, lookDy, n, alb, em);
    imageStore(oDepth, px, vec4(depth));
    imageStore(oNormals, px, n);
    imageStore(oAlbedo, px, alb);
    if (emissiveTarget) imageStore(oEmissive, px, em);
}
