// Stage 9 (raw), screen-space AO. Reads: depth, normals, the 4x4 rotation noise. Writes: ambient
// visibility (1 = open). Two methods, chosen per frame by u.ssaoMethod (quality.ssao_method):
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
    return vec4(ao, ao, ao, 1.0);
}

// GTAO: u.ssaoSamples depth taps in slices of 2 sides x kGtaoSteps. A horizon sample at distance
// d counts by ssaoKernelFalloff(d / radius) (the truth's weighting): the horizon is lerped from
// the tangent plane towards it, as XeGTAO does with its falloff.
const int kGtaoSteps = 4;
vec4 shadeGtao(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(1.0);
    vec2 uv = (vec2(px) + 0.5) * u.viewport.zw;
    vec3 p = viewFromDepth(uv, depth);
    vec3 n = normalize(mat3(u.view) * texelFetch(tNormals, px, 0).xyz);
    vec3 v = normalize(-p);
    float radius = u.ssaoRadius;
    // The radius in pixels at this depth (proj[1][1] = cot(fov / 2)).
    float radiusPx = radius / max(-p.z, 1e-4) * u.proj[1][1] * 0.5 * u.viewport.y;
    if (radiusPx < 1.0) return vec4(1.0);
    radiusPx = min(radiusPx, 0.25 * u.viewport.y);
    int slices = max(int(u.ssaoSamples) / (2 * kGtaoSteps), 1);
    // Stratified over the 4x4 tile the blur averages: the 16 pixels of a tile take 16 evenly
    // spaced slice angles (a Bayer order spreads neighbours apart) and 16 step offsets, so the
    // blurred result integrates the directions evenly (random rotations cluster and bias it).
    const int kBayer[16] = int[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);
    int cell = kBayer[(px.y % 4) * 4 + (px.x % 4)];
    float baseAngle = kPi * (float(cell) + 0.5) / (16.0 * float(max(int(u.ssaoSamples) / (2 * kGtaoSteps), 1)));
    float jitter = (float((cell * 7) % 16) + 0.5) / 16.0;
    ivec2 size = ivec2(u.viewport.xy);
    float visibility = 0.0;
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
        float low0 = cos(ang + 0.5 * kPi), low1 = cos(ang - 0.5 * kPi);
        float hc0 = low0, hc1 = low1;
        for (int k = 0; k < kGtaoSteps; ++k) {
            float t = (float(k) + jitter) / float(kGtaoSteps);
            float offset = max(t * t * radiusPx, float(k) + 1.0);
            for (int side = 0; side < 2; ++side) {
                vec2 spx = vec2(px) + 0.5 + omega * (side == 0 ? offset : -offset);
                ivec2 q = ivec2(floor(spx));
                if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) continue;
                float sd = texelFetch(tDepth, q, 0).r;
                if (isSky(sd)) continue;
                vec3 sp = viewFromDepth((vec2(q) + 0.5) * u.viewport.zw, sd);
                vec3 delta = sp - p;
                float dist = length(delta);
                if (dist < 1e-6) continue;
                float w = ssaoKernelFalloff(dist / radius);
                float c = dot(delta / dist, v);
                if (side == 0) hc0 = max(hc0, mix(low0, c, w));
                else hc1 = max(hc1, mix(low1, c, w));
            }
        }
        float h1 = acos(clamp(hc0, -1.0, 1.0)), h0 = -acos(clamp(hc1, -1.0, 1.0));
        visibility += gtaoSliceVisibility(h0, h1, ang, npLen);
    }
    // One slice's estimate exceeds 1 where the normal leans out of the slice's view plane (only
    // the average over directions is 1 on open ground): clamping here, before the blur averages
    // the tile's directions, would darken; the blur clamps instead.
    float ao = clamp(visibility / float(slices), 0.0, 2.0);
    return vec4(ao, ao, ao, 1.0);
}

vec4 shade(ivec2 px) { return u.ssaoMethod > 0.5 ? shadeGtao(px) : shadeCrytek(px); }
BODHI_PASS_MAIN(shade)
