// Display view of any stage for the 8-bit encoders. Reads: the stage buffer (tInput) or depth.
// Writes: sRGB RGBA8, rows top-down, at the asked size (with quality.supersample = k, the mean of
// the k x k rendered pixels' views). The mapping per stage is documented in docs/stages.md.
uniform int uMode;
vec4 viewAt(ivec2 px) {
    vec3 c;
    if (uMode == kViewLinearDepth) {
        float d = texelFetch(tDepth, px, 0).r;
        // Linear view depth over [near, far] on a log scale so both near and far detail show.
        float z = linearViewDepth(d);
        c = vec3(isSky(d) ? 1.0 : clamp(log(z / u.nearPlane) / log(u.farPlane / u.nearPlane), 0.0, 1.0));
        return vec4(c, 1.0);
    }
    // The moments map has its own (square) resolution: sample it by normalised coordinates.
    vec4 s = uMode == kViewMomentsMean ? textureLod(tInput, (vec2(px) + 0.5) * u.viewport.zw, 0.0)
                                       : texelFetch(tInput, px, 0);
    if (uMode == kViewNormals) {
        if (isSky(texelFetch(tDepth, px, 0).r)) return vec4(0.0, 0.0, 0.0, 1.0);
        return vec4(s.xyz * 0.5 + 0.5, 1.0);  // already display-referred: no sRGB curve
    }
    if (uMode == kViewMomentsMean) {
        // EVSM stores exp(c (2 d - 1)): shown as the depth d it encodes, as VSM's mean is.
        float c = clamp(u.evsmExponent, 1.0, kEvsmMaxExponent);
        float d = u.shadowFilter > 0.5 ? 0.5 * (log(max(s.r, 1e-37)) / c + 1.0) : s.r;
        return vec4(vec3(d), 1.0);
    }
    if (uMode == kViewScalar) c = vec3(s.r);
    else c = acesFilm(max(s.rgb, vec3(0.0)) * u.exposure);
    return vec4(linearToSrgb(c.r), linearToSrgb(c.g), linearToSrgb(c.b), 1.0);
}
vec4 shade(ivec2 px) {
    int k = int(u.supersample + 0.5);
    vec4 sum = vec4(0.0);
    for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) sum += viewAt(px * k + ivec2(i, j));
    return sum / float(k * k);
}
BODHI_PASS_MAIN(shade)
