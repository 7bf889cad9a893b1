// The scene's vertex data read as storage by the compute raster paths (vis_raster.comp,
// gbuffer_resolve.comp): scene::Vertex (kFloatsPerVertex floats), three indices per triangle,
// COLOR_0 as RGBA16 unorm (two uints a vertex; bound only when the scene has it), and the ray
// through a pixel meeting a triangle's plane, from which both reconstruct attributes.
layout(std430, binding = kSsboVertices) readonly buffer Vertices { float vtx[]; };
layout(std430, binding = kSsboIndices) readonly buffer Indices { uint idx[]; };
layout(std430, binding = kSsboColors) readonly buffer Colors { uint vcol[]; };

vec3 vtx3(uint v, uint o) {
    uint b = v * uint(kFloatsPerVertex) + o;
    return vec3(vtx[b], vtx[b + 1u], vtx[b + 2u]);
}
vec2 vtxUv(uint v) {
    uint b = v * uint(kFloatsPerVertex) + 6u;
    return vec2(vtx[b], vtx[b + 1u]);
}
vec4 vtxColor(uint v) { return vec4(unpackUnorm2x16(vcol[2u * v]), unpackUnorm2x16(vcol[2u * v + 1u])); }

// The ray through normalised device position `ndc` of the view `invViewProj` inverts: origin on
// the near plane, direction to the far plane (perspective or orthographic).
void ndcRay(mat4 invViewProj, vec2 ndc, out vec3 origin, out vec3 dir) {
    vec4 a = invViewProj * vec4(ndc, -1.0, 1.0);
    vec4 b = invViewProj * vec4(ndc, 1.0, 1.0);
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

// What the alpha test and the resolve need of triangle `tri` at window position `p` (pixels) of
// a `size` view: barycentrics, UV and its per-pixel derivatives, interpolated COLOR_0.
struct PixelAttribs {
    vec2 b;       // barycentrics of vertices 1 and 2
    vec2 uv, duvdx, duvdy;
    vec4 color;   // white when the scene has no COLOR_0
    vec3 dir;     // the view ray's direction
};

PixelAttribs pixelAttribs(uint tri, vec2 p, vec2 size, mat4 invViewProj, bool hasColor) {
    uint i0 = idx[tri * 3u], i1 = idx[tri * 3u + 1u], i2 = idx[tri * 3u + 2u];
    vec3 p0 = vtx3(i0, 0u), e1 = vtx3(i1, 0u) - p0, e2 = vtx3(i2, 0u) - p0;
    vec2 toNdc = 2.0 / size;
    vec3 o, d, ox, dx, oy, dy;
    ndcRay(invViewProj, p * toNdc - 1.0, o, d);
    ndcRay(invViewProj, (p + vec2(1.0, 0.0)) * toNdc - 1.0, ox, dx);
    ndcRay(invViewProj, (p + vec2(0.0, 1.0)) * toNdc - 1.0, oy, dy);
    PixelAttribs a;
    a.b = planeBary(o, d, p0, e1, e2);
    vec2 bx = planeBary(ox, dx, p0, e1, e2), by = planeBary(oy, dy, p0, e1, e2);
    vec2 uv0 = vtxUv(i0), duv1 = vtxUv(i1) - uv0, duv2 = vtxUv(i2) - uv0;
    a.uv = uv0 + duv1 * a.b.x + duv2 * a.b.y;
    a.duvdx = duv1 * (bx.x - a.b.x) + duv2 * (bx.y - a.b.y);
    a.duvdy = duv1 * (by.x - a.b.x) + duv2 * (by.y - a.b.y);
    a.dir = d;
    a.color = vec4(1.0);
    if (hasColor) {
        float w0 = 1.0 - a.b.x - a.b.y;
        a.color = vtxColor(i0) * w0 + vtxColor(i1) * a.b.x + vtxColor(i2) * a.b.y;
    }
    return a;
}
