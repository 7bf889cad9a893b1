// Stage 9 (raw), screen-space AO. Reads: depth, normals, the 4x4 rotation noise. Writes: ambient
// visibility (1 = open) as r + g, for ssao_blur.glsl to average r and add its own pixel's g:
// crytek writes (ao, 0); gtao writes (the occlusion its depth taps found, the exact visibility of
// the flat surface alone). Two methods, chosen per frame by u.ssaoMethod (quality.ssao_method):
// crytek  after Crytek/Chapman: samples in a normal-oriented hemisphere of radius u.ssaoRadius
//         view units; the range check fades occluders far behind the sample, which is what keeps
//         halos off silhouettes in front of distant walls.
// gtao    ground-truth AO (Jimenez et al. 2016): per slice direction the two horizons are
//         searched in the depth buffer and the cosine-weighted visible arc integrated in closed
//         form, so it estimates the same cosine-weighted AO the ray-traced truth is.
vec4 shadeCrytek(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(1.0);
    vec2 uv = (vec2(px) + 0.5) * u.viewport.zw;
    vec3 p = viewFromDepth(uv, depth);
    vec3 n = normalize(mat3(u.view) * texelFetch(tNormals, px, 0).xyz);
    vec3 rnd = vec3(texelFetch(tNoise, px % kNoiseSize, 0).xy, 0.0);
    vec3 t = rnd - n * dot(rnd, n);
    t = dot(t, t) > 1e-8 ? normalize(t) : normalize(cross(n, abs(n.y) < 0.9 ? vec3(0, 1, 0) : vec3(1, 0, 0)));
    mat3 tbn = mat3(t, cross(n, t), n);
    float radius = u.ssaoRadius;
    int samples = int(u.ssaoSamples);
    float occlusion = 0.0;
    for (int i = 0; i < samples; ++i) {
        vec3 s = p + tbn * u.ssaoKernel[i].xyz * radius;
        vec4 clip = u.proj * vec4(s, 1.0);
        vec2 suv = clip.xy / clip.w * 0.5 + 0.5;
        // Off-screen samples carry no information: count them as open, not occluded.
        if (any(lessThan(suv, vec2(0.0))) || any(greaterThan(suv, vec2(1.0)))) continue;
        float sd = texelFetch(tDepth, ivec2(suv * u.viewport.xy), 0).r;
        if (isSky(sd)) continue;
        float sceneZ = viewFromDepth(suv, sd).z;
        float range = smoothstep(0.0, 1.0, radius / abs(p.z - sceneZ));
        occlusion += (sceneZ >= s.z + 0.02 * radius ? 1.0 : 0.0) * range;
    }
    float ao = 1.0 - occlusion / float(max(samples, 1));
    return vec4(ao, 0.0, 0.0, 1.0);
}

// GTAO: u.ssaoSamples depth taps in slices of 2 sides x kGtaoSteps, plus 4 neighbours for the
// geometric normal (a tap is one textureGather, and one texelFetch more across a depth edge). A
// horizon sample at distance d counts by ssaoKernelFalloff(d / 2 / radius) (the truth's
// weighting, at the distance its rays hit): the horizon is lerped from the tangent plane towards
// it, as XeGTAO does with its falloff.
const int kGtaoSteps = 4;

// The view-space point under pixel position spx. Window depth is affine in screen position over a
// plane, so bilinear depth puts a sample of a flat surface exactly on it, where the nearest texel
// would sit up to half a pixel off the slice and tilt a near horizon by tens of degrees; across a
// depth edge (the four differ by more than 2%) the nearest texel, as blending would invent a
// surface. False where that texel is sky.
bool sampleSurface(vec2 spx, out vec3 sp) {
    vec2 base = floor(spx - 0.5);
    vec2 f = spx - 0.5 - base;
    vec4 g = textureGather(tDepth, (base + 1.0) * u.viewport.zw, 0);  // (0,1) (1,1) (1,0) (0,0)
    float lo = min(min(g.x, g.y), min(g.z, g.w)), hi = max(max(g.x, g.y), max(g.z, g.w));
    float d;
    if (hi < 1.0 && linearViewDepth(hi) - linearViewDepth(lo) < 0.02 * linearViewDepth(lo)) {
        d = mix(mix(g.w, g.z, f.x), mix(g.x, g.y, f.x), f.y);
    } else {
        d = texelFetch(tDepth, ivec2(floor(spx)), 0).r;
        if (isSky(d)) return false;
        spx = floor(spx) + 0.5;
    }
    sp = viewFromDepth(spx * u.viewport.zw, d);
    return true;
}

// The surface's own normal from the depth buffer: per axis the neighbour nearer in depth (so a
// silhouette does not bend it), or the shading normal where both neighbours are across an edge.
vec3 geometricNormal(ivec2 px, vec3 p, vec3 n) {
    ivec2 size = ivec2(u.viewport.xy);
    vec3 d[2];
    for (int a = 0; a < 2; ++a) {
        ivec2 e = a == 0 ? ivec2(1, 0) : ivec2(0, 1);
        vec3 best = vec3(0.0);
        float bestDz = 1e30;
        for (int s = -1; s <= 1; s += 2) {
            ivec2 q = px + s * e;
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) continue;
            float qd = texelFetch(tDepth, q, 0).r;
            if (isSky(qd)) continue;
            vec3 qp = viewFromDepth((vec2(q) + 0.5) * u.viewport.zw, qd);
            float dz = abs(qp.z - p.z);
            if (dz < bestDz) bestDz = dz, best = float(s) * (qp - p);
        }
        if (bestDz > 0.05 * abs(p.z)) return n;
        d[a] = best;
    }
    vec3 g = cross(d[0], d[1]);
    if (dot(g, g) < 1e-20) return n;
    g = normalize(g);
    return dot(g, p) > 0.0 ? -g : g;
}
vec4 shadeGtao(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(1.0, 0.0, 0.0, 1.0);
    vec2 uv = (vec2(px) + 0.5) * u.viewport.zw;
    vec3 p = viewFromDepth(uv, depth);
    vec3 n = normalize(mat3(u.view) * texelFetch(tNormals, px, 0).xyz);
    vec3 v = normalize(-p);
    vec3 ng = geometricNormal(px, p, n);
    // Control variate: the flat surface alone (horizons at its tangent plane, no taps) has the
    // closed-form cosine-weighted visibility (1 + n.ng) / 2, the view factor of a plane tilted
    // by acos(n.ng). Each slice's taps-free estimate of it is subtracted from the slice's full
    // estimate, so only the taps' occlusion carries the slice sampling's noise (and is blurred);
    // on normal-mapped ground that noise was most of the error.
    float plane = 0.5 + 0.5 * clamp(dot(n, ng), -1.0, 1.0);
    float radius = u.ssaoRadius;
    // The radius in pixels at this depth (proj[1][1] = cot(fov / 2)).
    float radiusPx = radius / max(-p.z, 1e-4) * u.proj[1][1] * 0.5 * u.viewport.y;
    if (radiusPx < 1.0) return vec4(0.0, plane, 0.0, 1.0);
    radiusPx = min(radiusPx, 0.25 * u.viewport.y);
    int slices = max(int(u.ssaoSamples) / (2 * kGtaoSteps), 1);
    // Stratified over the 4x4 tile the blur averages: the 16 pixels of a tile take 16 evenly
    // spaced slice angles (a Bayer order spreads neighbours apart) and 16 step offsets, so the
    // blurred result integrates the directions evenly (random rotations cluster and bias it).
    const int kBayer[16] = int[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);
    int cell = kBayer[(px.y % 4) * 4 + (px.x % 4)];
    float baseAngle = kPi * (float(cell) + 0.5) / (16.0 * float(slices));
    float jitter = (float((cell * 7) % 16) + 0.5) / 16.0;
    ivec2 size = ivec2(u.viewport.xy);
    float tapsChange = 0.0;  // what the taps take from the flat surface's visibility (<= 0)
    for (int s = 0; s < slices; ++s) {
        float phi = baseAngle + kPi * float(s) / float(slices);
        vec2 omega = vec2(cos(phi), sin(phi));
        vec3 dir = vec3(omega, 0.0);
        vec3 ortho = dir - dot(dir, v) * v;
        vec3 axis = normalize(cross(ortho, v));
        vec3 np = n - axis * dot(n, axis);
        float npLen = max(length(np), 1e-4);
        float cosN = clamp(dot(np, v) / npLen, -1.0, 1.0);
        float ang = (dot(ortho, np) < 0.0 ? -1.0 : 1.0) * acos(cosN);
        // Each side's horizon starts at the higher of the shading normal's tangent plane and
        // the depth buffer's own surface: a normal-mapped normal tilts its hemisphere under the
        // flat geometry, and the rays it sends there hit at once (the truth occludes them fully).
        vec3 gp = ng - axis * dot(ng, axis);
        float angG = (dot(ortho, gp) < 0.0 ? -1.0 : 1.0) *
                     acos(clamp(dot(gp, v) / max(length(gp), 1e-4), -1.0, 1.0));
        float low0 = max(cos(ang + 0.5 * kPi), cos(angG + 0.5 * kPi));
        float low1 = max(cos(ang - 0.5 * kPi), cos(angG - 0.5 * kPi));
        float hc0 = low0, hc1 = low1;
        for (int k = 0; k < kGtaoSteps; ++k) {
            float t = (float(k) + jitter) / float(kGtaoSteps);
            float offset = max(t * t * radiusPx, float(k) + 1.0);
            for (int side = 0; side < 2; ++side) {
                vec2 spx = vec2(px) + 0.5 + omega * (side == 0 ? offset : -offset);
                ivec2 q = ivec2(floor(spx));
                if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) continue;
                vec3 sp;
                if (!sampleSurface(spx, sp)) continue;
                vec3 delta = sp - p;
                float dist = length(delta);
                if (dist < 1e-6) continue;
                // The rays the sample's horizon takes away pass under it, so they hit nearer
                // than the sample: between the pixel and it on a height field. Weighted at the
                // midpoint, dist / 2 (at dist the estimate stayed too open by 0.02-0.03 in the
                // creases round the dragon).
                float w = ssaoKernelFalloff(0.5 * dist / radius);
                float c = dot(delta / dist, v);
                if (side == 0) hc0 = max(hc0, mix(low0, c, w));
                else hc1 = max(hc1, mix(low1, c, w));
            }
        }
        float h1 = acos(clamp(hc0, -1.0, 1.0)), h0 = -acos(clamp(hc1, -1.0, 1.0));
        float open0 = -acos(clamp(low1, -1.0, 1.0)), open1 = acos(clamp(low0, -1.0, 1.0));
        tapsChange += gtaoSliceVisibility(h0, h1, ang, npLen) -
                      gtaoSliceVisibility(open0, open1, ang, npLen);
    }
    // One slice's estimate may exceed 1 where the normal leans out of the slice's view plane
    // (only the average over directions is right): nothing is clamped before the blur averages
    // the tile's directions; it clamps the sum.
    return vec4(tapsChange / float(slices), plane, 0.0, 1.0);
}

vec4 shade(ivec2 px) { return u.ssaoMethod > 0.5 ? shadeGtao(px) : shadeCrytek(px); }
BODHI_PASS_MAIN(shade)
