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

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= int(u.viewport.x) || px.y >= int(u.viewport.y)) return;
    bool emissiveTarget = u.material.x > 0.5;
    uint id = vis[uint(px.y) * uint(u.viewport.x) + uint(px.x)].x;
    if (id == kVisEmpty) {
        if (uMaterial == 0u) {
            imageStore(oDepth, px, vec4(1.0));
            imageStore(oNormals, px, vec4(0.0));
            imageStore(oAlbedo, px, vec4(0.0));
            if (emissiveTarget) imageStore(oEmissive, px, vec4(0.0));
        }
        return;
    }
    if (triMaterial[id] != uMaterial) return;
    uint i0 = idx[id * 3u], i1 = idx[id * 3u + 1u], i2 = idx[id * 3u + 2u];
    vec3 p0 = vtx3(i0, 0u), p1 = vtx3(i1, 0u), p2 = vtx3(i2, 0u);
    vec3 e1 = p1 - p0, e2 = p2 - p0;
    PixelAttribs a = pixelAttribs(id, vec2(px) + 0.5, u.viewport.xy, u.invViewProj, m.alpha.z > 0.5);
    vec3 w = vec3(1.0 - a.b.x - a.b.y, a.b.x, a.b.y);

    SurfaceIn s;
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

    vec4 clip = u.viewProj * vec4(s.world, 1.0);
    float depth = clamp(clip.z / clip.w * 0.5 + 0.5, 0.0, 1.0);
    vec4 n, alb, em;
    shadeSurface(s, n, alb, em);
    imageStore(oDepth, px, vec4(depth));
    imageStore(oNormals, px, n);
    imageStore(oAlbedo, px, alb);
    if (emissiveTarget) imageStore(oEmissive, px, em);
}
