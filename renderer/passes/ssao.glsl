// Stage 9 (raw), SSAO after Crytek/Chapman. Reads: depth, normals, the 4x4 rotation noise.
// Writes: ambient visibility (1 = open). Samples live in a normal-oriented hemisphere of radius
// u.ssaoParams.x view units; the range check fades occluders far behind the sample, which is
// what keeps halos off silhouettes in front of distant walls.
vec4 shade(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(1.0);
    vec2 uv = (vec2(px) + 0.5) * u.viewport.zw;
    vec3 p = viewFromDepth(uv, depth);
    vec3 n = normalize(mat3(u.view) * texelFetch(tNormals, px, 0).xyz);
    vec3 rnd = vec3(texelFetch(tNoise, px % kNoiseSize, 0).xy, 0.0);
    vec3 t = rnd - n * dot(rnd, n);
    t = dot(t, t) > 1e-8 ? normalize(t) : normalize(cross(n, abs(n.y) < 0.9 ? vec3(0, 1, 0) : vec3(1, 0, 0)));
    mat3 tbn = mat3(t, cross(n, t), n);
    float radius = u.ssaoParams.x;
    int samples = int(u.ssaoParams.y);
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
BODHI_PASS_MAIN(shade)
