// Compute rasteriser (ComputeRaster.cpp). Reads: the scene's vertex and index buffers as storage,
// RasterUniforms. Writes: the visibility buffer (ordered depth, triangle id per pixel) or, for the
// shadow map, depth alone; the list of triangles too large for one thread.
//
// Built twice: BODHI_RASTER_SMALL runs one thread per triangle and covers every triangle whose
// pixel bounding box is at most kRasterSmallMax a side (most triangles of a dense mesh), listing
// the others; BODHI_RASTER_BIG runs kRasterTile² threads per (listed triangle, slice) and covers
// one pixel per thread per tile, so a triangle that fills the screen is spread over many cores.
//
// Coverage follows the hardware's rules: vertices snapped to 1/256 pixel, pixel centres sampled,
// a top-left tie rule, near-plane clipping in clip space, depth clipped to [-1, 1] per pixel.
// Alpha-tested materials (glTF MASK and BLEND's dither) are dispatched one mesh at a time with
// their material bound (RasterUniforms::mode.z): each covered pixel then reconstructs its UV by
// the resolve's ray-plane intersection and runs the G-buffer's own alphaCovers(), so the cut-out
// is the same in the G-buffer, the shadow map and the hardware path.
#include "gbuffer_surface.glsl"
#include "vertex_fetch.glsl"
#if defined(BODHI_DEPTH_ONLY)
layout(std430, binding = kSsboVis) buffer Vis { uint vis[]; };
#elif defined(BODHI_ATOMIC64)
layout(std430, binding = kSsboVis) buffer Vis { uint64_t vis[]; };
#else
layout(std430, binding = kSsboVis) buffer Vis { uvec2 vis[]; };  // x: triangle id, y: depth
#endif
// header: the indirect dispatch of the big pass (x = listed triangles, y = slices, z = 1).
layout(std430, binding = kSsboBigTris) buffer BigTris { uvec4 bigHeader; uint bigTris[]; };
layout(std140, binding = kUboRaster) uniform RasterBlock { RasterUniforms r; };

#ifdef BODHI_RASTER_SMALL
layout(local_size_x = kRasterGroup) in;
#else
layout(local_size_x = kRasterTile, local_size_y = kRasterTile) in;
#endif

// Floats order like their bits once negatives are flipped: atomicMin on uints then orders depth.
uint orderedBits(float f) {
    uint b = floatBitsToUint(f);
    return (b & 0x80000000u) != 0u ? ~b : (b | 0x80000000u);
}

vec4 clipPosition(uint v) {
    uint o = v * uint(kFloatsPerVertex);
    return r.viewProj * vec4(vtx[o], vtx[o + 1u], vtx[o + 2u], 1.0);
}

// One screen-space triangle, counter-clockwise after set-up, in pixels snapped to 1/256.
struct Tri {
    vec2 a, b, c;
    vec3 z;        // ndc depth at a, b, c
    float area;    // twice the signed area (> 0)
    ivec2 lo, hi;  // inclusive pixel bounds, clamped to the target
    bvec3 topLeft; // per edge (bc, ca, ab): ties count as inside
};

// Evaluated from the edge's lexicographically smaller end, then signed: the two triangles sharing
// an edge compute bit-identical values of opposite sign, so float rounding (and an FMA the driver
// may contract) can no longer leave a pixel centre on the edge outside both (a crack that showed
// the surface behind as a single dark pixel) or inside both.
float edgeFn(vec2 a, vec2 b, vec2 p) {
    bool swap = a.x > b.x || (a.x == b.x && a.y > b.y);
    vec2 s = swap ? b : a, e = swap ? a : b;
    float f = (e.x - s.x) * (p.y - s.y) - (e.y - s.y) * (p.x - s.x);
    return swap ? -f : f;
}

// In y-up window space a counter-clockwise triangle's left edges run downwards and its top edge
// is horizontal, running towards -x.
bool isTopLeft(vec2 from, vec2 to) { return to.y < from.y || (to.y == from.y && to.x < from.x); }

vec2 toPixels(vec4 c) {
    vec2 ndc = c.xy / c.w;
    vec2 px = (ndc * 0.5 + 0.5) * vec2(r.target.xy);
    return floor(px * 256.0 + 0.5) / 256.0;
}

// False when the triangle is degenerate, culled or covers no pixel centre of the target.
bool setupTri(vec4 c0, vec4 c1, vec4 c2, bool backFacing, out Tri t) {
    t.a = toPixels(c0);
    t.b = toPixels(c1);
    t.c = toPixels(c2);
    t.z = vec3(c0.z / c0.w, c1.z / c1.w, c2.z / c2.w);
    t.area = edgeFn(t.a, t.b, t.c);
    if (!(abs(t.area) > 0.0)) return false;  // degenerate (or NaN)
    if (r.target.w == 1 && backFacing) return false;
    if (t.area < 0.0) {  // clockwise on screen: swap so that inside means every edge >= 0
        vec2 s = t.b; t.b = t.c; t.c = s;
        float zs = t.z.y; t.z.y = t.z.z; t.z.z = zs;
        t.area = -t.area;
    }
    vec2 mn = min(t.a, min(t.b, t.c)), mx = max(t.a, max(t.b, t.c));
    // Pixel x covers centre x + 0.5: the centres inside [mn, mx].
    t.lo = max(ivec2(ceil(mn - 0.5)), ivec2(0));
    t.hi = min(ivec2(floor(mx - 0.5)), r.target.xy - 1);
    t.topLeft = bvec3(isTopLeft(t.b, t.c), isTopLeft(t.c, t.a), isTopLeft(t.a, t.b));
    return t.lo.x <= t.hi.x && t.lo.y <= t.hi.y;
}

void writeSample(ivec2 px, float zNdc, uint triId) {
    uint i = uint(px.y) * uint(r.target.x) + uint(px.x);
    uint d = orderedBits(zNdc * r.depthMap.x + r.depthMap.y);
#if defined(BODHI_DEPTH_ONLY)
    atomicMin(vis[i], d);
#elif defined(BODHI_ATOMIC64)
    atomicMin(vis[i], (uint64_t(d) << 32) | uint64_t(triId));
#else
    if (r.mode.x == kRasterVisId) {
        if (vis[i].y == d) atomicMin(vis[i].x, triId);
    } else {
        atomicMin(vis[i].y, d);
    }
#endif
}

void samplePixel(Tri t, ivec2 px, uint triId) {
    vec2 p = vec2(px) + 0.5;
    float w0 = edgeFn(t.b, t.c, p), w1 = edgeFn(t.c, t.a, p), w2 = edgeFn(t.a, t.b, p);
    if (w0 < 0.0 || w1 < 0.0 || w2 < 0.0) return;
    if ((w0 == 0.0 && !t.topLeft.x) || (w1 == 0.0 && !t.topLeft.y) || (w2 == 0.0 && !t.topLeft.z))
        return;
    float z = (w0 * t.z.x + w1 * t.z.y + w2 * t.z.z) / t.area;
    if (z < -1.0 || z > 1.0) return;  // outside the near/far planes
    if (r.mode.z != 0) {
        PixelAttribs a = pixelAttribs(triId, p, vec2(r.target.xy), r.invViewProj, m.alpha.z > 0.5);
        if (!alphaCovers(surfaceAlpha(a.uv, a.duvdx, a.duvdy, a.color), px)) return;
    }
    writeSample(px, z, triId);
}

// The triangle clipped to the near plane (z >= -w) as a fan of one or two triangles.
int clipNear(vec4 c[3], out vec4 poly[4]) {
    int n = 0;
    for (int i = 0; i < 3; ++i) {
        vec4 a = c[i], b = c[(i + 1) % 3];
        float da = a.z + a.w, db = b.z + b.w;
        if (da >= 0.0) poly[n++] = a;
        if ((da >= 0.0) != (db >= 0.0)) poly[n++] = mix(a, b, da / (da - db));
    }
    return n;
}

// Set-up of triangle `triId`: up to two screen triangles after near clipping.
int setupTriangle(uint triId, out Tri tris[2]) {
    vec4 c[3];
    c[0] = clipPosition(idx[triId * 3u]);
    c[1] = clipPosition(idx[triId * 3u + 1u]);
    c[2] = clipPosition(idx[triId * 3u + 2u]);
    // Trivially outside one clip plane: nothing to do.
    for (int k = 0; k < 3; ++k) {
        if (c[0][k] > c[0].w && c[1][k] > c[1].w && c[2][k] > c[2].w) return 0;
        if (c[0][k] < -c[0].w && c[1][k] < -c[1].w && c[2][k] < -c[2].w) return 0;
    }
    // Facing from the clip-space determinant: valid whatever the signs of w.
    float det = determinant(mat3(c[0].xyw, c[1].xyw, c[2].xyw));
    bool back = det < 0.0;
    int n = 0;
    if (c[0].z >= -c[0].w && c[1].z >= -c[1].w && c[2].z >= -c[2].w) {
        if (setupTri(c[0], c[1], c[2], back, tris[n])) ++n;
    } else {
        vec4 poly[4];
        int m = clipNear(c, poly);
        for (int i = 1; i + 1 < m; ++i)
            if (setupTri(poly[0], poly[i], poly[i + 1], back, tris[n])) ++n;
    }
    return n;
}

#ifdef BODHI_RASTER_SMALL
void main() {
    if (gl_GlobalInvocationID.x >= uint(r.target.z)) return;
    uint triId = uint(r.mode.y) + gl_GlobalInvocationID.x;
    Tri tris[2];
    int n = setupTriangle(triId, tris);
    if (n == 0) return;
    ivec2 lo = tris[0].lo, hi = tris[0].hi;
    if (n == 2) {
        lo = min(lo, tris[1].lo);
        hi = max(hi, tris[1].hi);
    }
    if (hi.x - lo.x >= kRasterSmallMax || hi.y - lo.y >= kRasterSmallMax) {
        bigTris[atomicAdd(bigHeader.x, 1u)] = triId;
        return;
    }
    for (int k = 0; k < n; ++k)
        for (int y = tris[k].lo.y; y <= tris[k].hi.y; ++y)
            for (int x = tris[k].lo.x; x <= tris[k].hi.x; ++x) samplePixel(tris[k], ivec2(x, y), triId);
}
#else
void main() {
    uint triId = bigTris[gl_WorkGroupID.x];
    Tri tris[2];
    int n = setupTriangle(triId, tris);
    for (int k = 0; k < n; ++k) {
        ivec2 span = tris[k].hi - tris[k].lo + 1;
        ivec2 tiles = (span + kRasterTile - 1) / kRasterTile;
        int count = tiles.x * tiles.y;
        for (int tile = int(gl_WorkGroupID.y); tile < count; tile += kRasterSlices) {
            ivec2 px = tris[k].lo + ivec2(tile % tiles.x, tile / tiles.x) * kRasterTile +
                       ivec2(gl_LocalInvocationID.xy);
            if (px.x <= tris[k].hi.x && px.y <= tris[k].hi.y) samplePixel(tris[k], px, triId);
        }
    }
}
#endif
