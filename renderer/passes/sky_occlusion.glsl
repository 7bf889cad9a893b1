// Sky occlusion, part 2. Reads: depth, normals, the sky-visibility maps (SkyVisibilityPass).
// Runs at one pixel in skyTraceScale() x skyTraceScale() (quality.sky_occlusion_scale): output
// pixel h traces rendered pixel h * skyTraceScale(); sky_occlusion_up.glsl fills in the others.
// Writes: rgb, the share of the sky's irradiance that reaches the pixel past the scene itself
// (per channel: the sky is bluer above than at the horizon); a, the share of the sky seen in
// the reflection lobe. Each sky direction k carries power P_k, the sky nearest to it; the pixel
// sees it where no surface lies between it and the sky in k's depth map (2x2 hardware PCF).
//   diffuse  = sum P_k max(0, n.w_k) V_k / sum P_k max(0, n.w_k)
//   specular = sum |P_k| max(0, r.w_k)^p V_k / sum |P_k| max(0, r.w_k)^p   (n.w_k > 0 only)
// The diffuse and reflection stages multiply their sky terms by these ratios, so the unoccluded
// sky keeps its exact irradiance map and cube; only the occlusion is discretised.

vec4 shade(ivec2 traced) {
    ivec2 px = min(traced * skyTraceScale(), ivec2(u.viewport.xy) - 1);
    float depth = texelFetch(tDepth, px, 0).r;
    if (isSky(depth) || so.params.w < 0.5) return vec4(1.0);
    vec4 nr = texelFetch(tNormals, px, 0);
    vec3 n = nr.xyz;
    vec3 world = worldFromDepth(px, depth);
    vec3 r = reflect(normalize(world - u.eyePos.xyz), n);
    float lobe = skyLobeExponent(nr.w);
    // Offset along the normal (a texel and a half): the surface must not occlude itself.
    vec3 p = world + n * so.params.y;
    vec3 dSum = vec3(0.0), dVis = vec3(0.0);
    float sSum = 0.0, sVis = 0.0;
    int count = int(so.params.x);
    for (int k = 0; k < count; ++k) {
        vec3 w = so.dir[k].xyz;
        float cn = dot(n, w);
        if (cn <= 0.0) continue;
        vec3 m = skyMapCoord(p, so.centreRadius, w, so.tangent[k].xyz, so.bitangent[k].xyz);
        float vis = texture(tSkyVisibility, vec4(m.xy, float(k), m.z - so.params.z));
        vec3 wd = so.power[k].rgb * cn;
        float ws = luminance(so.power[k].rgb) * pow(max(dot(r, w), 0.0), lobe);
        dSum += wd;
        dVis += wd * vis;
        sSum += ws;
        sVis += ws * vis;
    }
    vec3 diffuse = vec3(dSum.r > 0.0 ? dVis.r / dSum.r : 1.0, dSum.g > 0.0 ? dVis.g / dSum.g : 1.0,
                        dSum.b > 0.0 ? dVis.b / dSum.b : 1.0);
    float specular = sSum > 0.0 ? sVis / sSum : 1.0;
    return vec4(clamp(diffuse, 0.0, 1.0), clamp(specular, 0.0, 1.0));
}
BODHI_PASS_MAIN(shade)
