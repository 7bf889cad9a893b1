// Temporal resolve (TemporalPass.h says what and why). One invocation per output pixel.
// Reads: depth and the graded frame (tInput) at the render size, jittered; the history's colour
// (rgb, a: samples) and linear view depth at the asked size. Writes both for the next frame.
layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(std140, binding = kUboTemporal) uniform TemporalBlock { TemporalUniforms t; };
layout(binding = kTexHistory) uniform sampler2D tHistory;
layout(binding = kTexHistoryDepth) uniform sampler2D tHistoryDepth;
layout(binding = kImgOut, rgba16f) uniform writeonly image2D oColor;
layout(binding = kImgOutDepth, r16f) uniform writeonly image2D oDepth;

vec3 rgbToYcocg(vec3 c) {
    return vec3(0.25 * c.r + 0.5 * c.g + 0.25 * c.b, 0.5 * c.r - 0.5 * c.b,
                -0.25 * c.r + 0.5 * c.g - 0.25 * c.b);
}
vec3 ycocgToRgb(vec3 y) { return vec3(y.x + y.y - y.z, y.x + y.z, y.x - y.y - y.z); }

// A value that is not a finite colour (a NaN or Inf from any pass) counts as black, so it
// cannot enter the history and live there forever.
vec3 finite(vec3 c) {
    return any(isnan(c)) || any(isinf(c)) ? vec3(0.0) : c;
}

// The history at uv through a Catmull-Rom filter, from 5 bilinear taps (the 4x4 kernel's
// corners, whose weights are small, left out and the rest renormalised).
vec3 historyCatmullRom(vec2 uv) {
    vec2 size = t.size.xy;
    vec2 pos = uv * size;
    vec2 c = floor(pos - 0.5) + 0.5;
    vec2 f = pos - c;
    vec2 w0 = f * (-0.5 + f * (1.0 - 0.5 * f));
    vec2 w1 = 1.0 + f * f * (-2.5 + 1.5 * f);
    vec2 w2 = f * (0.5 + f * (2.0 - 1.5 * f));
    vec2 w3 = f * f * (-0.5 + 0.5 * f);
    vec2 w12 = w1 + w2;
    vec2 p0 = (c - 1.0) / size, p3 = (c + 2.0) / size, p12 = (c + w2 / w12) / size;
    vec3 sum = textureLod(tHistory, vec2(p12.x, p0.y), 0.0).rgb * (w12.x * w0.y) +
               textureLod(tHistory, vec2(p0.x, p12.y), 0.0).rgb * (w0.x * w12.y) +
               textureLod(tHistory, p12, 0.0).rgb * (w12.x * w12.y) +
               textureLod(tHistory, vec2(p3.x, p12.y), 0.0).rgb * (w3.x * w12.y) +
               textureLod(tHistory, vec2(p12.x, p3.y), 0.0).rgb * (w12.x * w3.y);
    float w = w12.x * w0.y + w0.x * w12.y + w12.x * w12.y + w3.x * w12.y + w12.x * w3.y;
    return max(finite(sum / w), vec3(0.0));
}

// Clips `h` to the box [lo, hi] along the line towards the box's centre (keeps its hue where
// only its brightness is out, unlike a per-channel clamp).
vec3 clipToBox(vec3 h, vec3 lo, vec3 hi) {
    vec3 centre = 0.5 * (lo + hi), extent = max(0.5 * (hi - lo), vec3(1e-5));
    vec3 d = h - centre;
    vec3 a = abs(d / extent);
    float m = max(a.x, max(a.y, a.z));
    return m > 1.0 ? centre + d / m : h;
}

// Whether the history's depth near `pos` (output pixels) matches `expected` (the linear view
// depth this surface had in the previous frame): any of the 2x2 texels around it.
bool historyDepthMatches(vec2 pos, float expected) {
    ivec2 size = ivec2(t.size.xy);
    ivec2 base = ivec2(floor(pos - 0.5));
    float tolerance = 0.02 * expected + 1e-4;
    for (int j = 0; j <= 1; ++j)
        for (int i = 0; i <= 1; ++i) {
            ivec2 q = clamp(base + ivec2(i, j), ivec2(0), size - 1);
            if (abs(texelFetch(tHistoryDepth, q, 0).r - expected) <= tolerance) return true;
        }
    return false;
}

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    ivec2 outSize = ivec2(t.size.xy);
    if (px.x >= outSize.x || px.y >= outSize.y) return;
    vec2 renderSize = t.size.zw;
    vec2 uv = (vec2(px) + 0.5) / t.size.xy;
    // The output pixel's centre in render pixels; render pixel q's sample lies at q + 0.5 + jitter.
    vec2 centre = uv * renderSize;
    ivec2 q0 = ivec2(floor(centre - t.jitter.xy));
    float outPerRender = t.size.x / renderSize.x;

    // The 3x3 render samples around it: two Gaussian reconstructions of this pixel (weights by
    // distance d in output pixels), their moments for the clip box, and the closest depth (so a
    // silhouette reprojects with the surface in front). The sharp one, exp(-t.motion.z d^2),
    // feeds a history, whose mean over the jitter phases then has the pixel's own footprint;
    // the wide one, exp(-t.motion.w d^2), stands alone where there is little history (a single
    // jittered sample would sit up to half a pixel off the pixel's centre).
    vec3 sum = vec3(0.0), sumWide = vec3(0.0), m1 = vec3(0.0), m2 = vec3(0.0);
    float wSum = 0.0, wMax = 0.0, wSumWide = 0.0, wMaxWide = 0.0, closest = 2.0;
    ivec2 closestAt = q0;
    ivec2 last = ivec2(renderSize) - 1;
    for (int j = -1; j <= 1; ++j)
        for (int i = -1; i <= 1; ++i) {
            ivec2 q = clamp(q0 + ivec2(i, j), ivec2(0), last);
            vec3 c = max(finite(texelFetch(tInput, q, 0).rgb), vec3(0.0));
            vec3 y = rgbToYcocg(c);
            m1 += y;
            m2 += y * y;
            vec2 d = (vec2(q) + 0.5 + t.jitter.xy - centre) * outPerRender;
            float w = exp(-t.motion.z * dot(d, d)), wide = exp(-t.motion.w * dot(d, d));
            sum += c * w;
            wSum += w;
            wMax = max(wMax, w);
            sumWide += c * wide;
            wSumWide += wide;
            wMaxWide = max(wMaxWide, wide);
            float z = texelFetch(tDepth, q, 0).r;
            if (z < closest) {
                closest = z;
                closestAt = q;
            }
        }
    vec3 current = sum / max(wSum, 1e-6);
    vec3 currentWide = sumWide / max(wSumWide, 1e-6);

    // Where that surface was in the previous frame: its world position from this frame's
    // jittered sample, projected by the previous (and this) frame's unjittered matrices.
    vec2 ndc = (vec2(closestAt) + 0.5) / renderSize * 2.0 - 1.0;
    vec4 wp = u.invViewProj * vec4(ndc, min(closest, 1.0) * 2.0 - 1.0, 1.0);
    vec3 world = wp.xyz / wp.w;
    vec4 prevClip = t.prevViewProj * vec4(world, 1.0);
    vec4 curClip = t.viewProj * vec4(world, 1.0);
    float viewDepth = curClip.w;
    vec2 motion = (prevClip.xy / prevClip.w - curClip.xy / curClip.w) * 0.5;
    vec2 prevUv = uv + motion;

    float samples = 0.0;
    vec3 history = current;
    bool usable = t.jitter.z > 0.5 && prevClip.w > 0.0 && all(greaterThanEqual(prevUv, vec2(0.0))) &&
                  all(lessThanEqual(prevUv, vec2(1.0)));
    if (usable) usable = historyDepthMatches(prevUv * t.size.xy, prevClip.w);
    if (usable) {
        samples = textureLod(tHistory, prevUv, 0.0).a;
        samples = isnan(samples) || isinf(samples) ? 0.0 : clamp(samples, 0.0, t.params.x);
        if (t.params.z > 0.5) samples = min(samples, t.params.y);
        // Each frame a moving pixel's history is resampled, which blurs it a little more: the
        // faster it moves, the fewer frames it keeps (t.motion.x at t.motion.y output pixels).
        float moving = clamp(length(motion * t.size.xy) / t.motion.y, 0.0, 1.0);
        samples = min(samples, mix(t.params.x, t.motion.x, moving));
        // A pixel at rest has its history where it was: its box is wider, so the jittered
        // samples of fine detail (which spread the 3x3 less than the detail itself does) do not
        // clip a converged mean back towards one frame's.
        float gamma = mix(t.clip.x, t.clip.y, moving);
        vec3 mean = m1 / 9.0;
        vec3 sigma = sqrt(max(m2 / 9.0 - mean * mean, vec3(0.0)));
        vec3 h = rgbToYcocg(historyCatmullRom(prevUv));
        history = ycocgToRgb(clipToBox(h, mean - gamma * sigma, mean + gamma * sigma));
    }
    // From no history to half a sample's worth (what a moving pixel keeps), the wide
    // reconstruction gives way to the sharp one.
    float sharp = clamp(samples * 2.0, 0.0, 1.0);
    current = mix(currentWide, current, sharp);
    wMax = mix(wMaxWide, wMax, sharp);
    // A running mean in which each frame counts by how near its sample fell to this pixel.
    float alpha = samples > 0.0 ? wMax / (samples + wMax) : 1.0;
    vec3 resolved = finite(mix(history, current, alpha));
    float count = min(samples + wMax, t.params.x);
    imageStore(oColor, px, vec4(max(resolved, vec3(0.0)), samples > 0.0 ? count : 1.0));
    imageStore(oDepth, px, vec4(viewDepth, 0.0, 0.0, 0.0));
}
