// Sky occlusion, part 3 (quality.sky_occlusion_scale > 1). Reads: depth, normals, the traced sky
// occlusion (tInput: pixel h holds rendered pixel h * skyTraceScale()). Writes: the sky occlusion of
// every rendered pixel, from the four traced pixels around it: bilinear weights, times how well
// each traced pixel lies on this pixel's surface (its distance from the pixel's tangent plane,
// against 1% of the view depth) and faces its way (normals). A pixel that none of the four
// resembles (a thin part between them) takes the one nearest its plane. Sky occlusion varies
// slowly across a surface, so most of its error is at silhouettes, which the weights keep.

vec4 shade(ivec2 px) {
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth)) return vec4(1.0);
    vec3 n = texelFetch(tNormals, px, 0).xyz;
    vec3 p = worldFromDepth(px, depth);
    float tolerance = max(0.01 * linearViewDepth(depth), 1e-4);
    ivec2 traced = textureSize(tInput, 0);
    ivec2 last = ivec2(u.viewport.xy) - 1;
    vec2 f = vec2(px) / float(skyTraceScale());
    ivec2 i0 = ivec2(floor(f));
    vec2 b = f - vec2(i0);
    vec4 sum = vec4(0.0);
    float weights = 0.0, nearest = 1e30;
    vec4 fallback = vec4(1.0);
    for (int j = 0; j <= 1; ++j)
        for (int i = 0; i <= 1; ++i) {
            ivec2 h = min(i0 + ivec2(i, j), traced - 1);
            ivec2 q = min(h * skyTraceScale(), last);
            float dq = texelFetch(tDepth, q, 0).r;
            if (isSky(dq)) continue;
            vec4 v = texelFetch(tInput, h, 0);
            float plane = abs(dot(n, worldFromDepth(q, dq) - p)) / tolerance;
            if (plane < nearest) {
                nearest = plane;
                fallback = v;
            }
            float facing = max(dot(n, texelFetch(tNormals, q, 0).xyz), 0.0);
            float w = (i == 1 ? b.x : 1.0 - b.x) * (j == 1 ? b.y : 1.0 - b.y) *
                      (facing * facing) / (1.0 + plane * plane);
            sum += w * v;
            weights += w;
        }
    return weights > 1e-4 ? sum / weights : fallback;
}
BODHI_PASS_MAIN(shade)
