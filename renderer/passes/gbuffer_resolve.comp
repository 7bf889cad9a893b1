// G-buffer resolve of the compute raster (GBufferPass, compute path), run once per material.
// Reads: the visibility buffer (triangle id per pixel), the scene's vertex and index buffers, the
// per-triangle material ids, the material's block and textures. Writes: depth (R32F window depth),
// normals and albedo, exactly what the hardware path writes, for this material's pixels; the
// first material's dispatch also writes the empty (sky) pixels.
//
// Attributes are reconstructed by intersecting the pixel's view ray with the triangle's plane:
// perspective-correct barycentrics whether or not a vertex lies behind the eye, and the rays
// through the next pixel right and up give the analytic UV derivatives for texture LOD.
#include "gbuffer_surface.glsl"

layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(std430, binding = kSsboVis) readonly buffer Vis { uvec2 vis[]; };  // x id, y depth
layout(std430, binding = kSsboVertices) readonly buffer Vertices { float vtx[]; };
layout(std430, binding = kSsboIndices) readonly buffer Indices { uint idx[]; };
layout(std430, binding = kSsboTriMaterial) readonly buffer TriMaterial { uint triMaterial[]; };
layout(binding = kImgDepth, r32f) writeonly uniform image2D oDepth;
layout(binding = kImgNormals, rgba16f) writeonly uniform image2D oNormals;
layout(binding = kImgAlbedo, rgba16f) writeonly uniform image2D oAlbedo;
uniform uint uMaterial;

vec3 vtx3(uint v, uint o) { uint b = v * uint(kFloatsPerVertex) + o; return vec3(vtx[b], vtx[b + 1u], vtx[b + 2u]); }

// The view ray through window position `p` (pixels): origin on the near plane, direction.
void pixelRay(vec2 p, out vec3 origin, out vec3 dir) {
    vec2 ndc = p * u.viewport.zw * 2.0 - 1.0;
    vec4 a = u.invViewProj * vec4(ndc, -1.0, 1.0);
    vec4 b = u.invViewProj * vec4(ndc, 1.0, 1.0);
    origin = a.xyz / a.w;
    dir = b.xyz / b.w - origin;
}

// Barycentrics (of p1, p2) where the ray meets the triangle's plane (Moller-Trumbore, unbounded).
vec2 planeBary(vec3 o, vec3 d, vec3 p0, vec3 e1, vec3 e2) {
    vec3 pv = cross(d, e2);
    float det = dot(e1, pv);
    float inv = abs(det) > 1e-30 ? 1.0 / det : 0.0;
    vec3 tv = o - p0;
    return vec2(dot(tv, pv), dot(d, cross(tv, e1))) * inv;
}

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= int(u.viewport.x) || px.y >= int(u.viewport.y)) return;
    uint id = vis[uint(px.y) * uint(u.viewport.x) + uint(px.x)].x;
    if (id == kVisEmpty) {
        if (uMaterial == 0u) {
            imageStore(oDepth, px, vec4(1.0));
            imageStore(oNormals, px, vec4(0.0));
            imageStore(oAlbedo, px, vec4(0.0));
        }
        return;
    }
    if (triMaterial[id] != uMaterial) return;
    uint i0 = idx[id * 3u], i1 = idx[id * 3u + 1u], i2 = idx[id * 3u + 2u];
    vec3 p0 = vtx3(i0, 0u), p1 = vtx3(i1, 0u), p2 = vtx3(i2, 0u);
    vec3 e1 = p1 - p0, e2 = p2 - p0;

    vec3 o, d, ox, dxr, oy, dyr;
    vec2 c = vec2(px) + 0.5;
    pixelRay(c, o, d);
    pixelRay(c + vec2(1.0, 0.0), ox, dxr);
    pixelRay(c + vec2(0.0, 1.0), oy, dyr);
    vec2 b = planeBary(o, d, p0, e1, e2);
    vec2 bx = planeBary(ox, dxr, p0, e1, e2);
    vec2 by = planeBary(oy, dyr, p0, e1, e2);
    vec3 w = vec3(1.0 - b.x - b.y, b.x, b.y);

    vec2 uv0 = vec2(vtx[i0 * uint(kFloatsPerVertex) + 6u], vtx[i0 * uint(kFloatsPerVertex) + 7u]);
    vec2 uv1 = vec2(vtx[i1 * uint(kFloatsPerVertex) + 6u], vtx[i1 * uint(kFloatsPerVertex) + 7u]);
    vec2 uv2 = vec2(vtx[i2 * uint(kFloatsPerVertex) + 6u], vtx[i2 * uint(kFloatsPerVertex) + 7u]);
    vec2 duv1 = uv1 - uv0, duv2 = uv2 - uv0;
    vec2 uv = uv0 + duv1 * b.x + duv2 * b.y;

    SurfaceIn s;
    s.world = p0 + e1 * b.x + e2 * b.y;
    s.normal = vtx3(i0, 3u) * w.x + vtx3(i1, 3u) * w.y + vtx3(i2, 3u) * w.z;
    const uint k = uint(kFloatsPerVertex);
    uint t0 = i0 * k + 8u, t1 = i1 * k + 8u, t2 = i2 * k + 8u;
    s.tangent = vec4(vtx[t0], vtx[t0 + 1u], vtx[t0 + 2u], vtx[t0 + 3u]) * w.x +
                vec4(vtx[t1], vtx[t1 + 1u], vtx[t1 + 2u], vtx[t1 + 3u]) * w.y +
                vec4(vtx[t2], vtx[t2 + 1u], vtx[t2 + 2u], vtx[t2 + 3u]) * w.z;
    s.uv = uv;
    s.duvdx = duv1 * (bx.x - b.x) + duv2 * (bx.y - b.y);
    s.duvdy = duv1 * (by.x - b.x) + duv2 * (by.y - b.y);
    // Counter-clockwise as seen along the ray is the front, as glFrontFace(GL_CCW).
    s.front = dot(cross(e1, e2), d) < 0.0;

    vec4 clip = u.viewProj * vec4(s.world, 1.0);
    float depth = clamp(clip.z / clip.w * 0.5 + 0.5, 0.0, 1.0);
    vec4 n, a;
    shadeSurface(s, n, a);
    imageStore(oDepth, px, vec4(depth));
    imageStore(oNormals, px, n);
    imageStore(oAlbedo, px, a);
}
