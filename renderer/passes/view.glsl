// Display view of any stage for the 8-bit encoders. Reads: the stage buffer (tInput) or depth.
// Writes: sRGB RGBA8, rows top-down, at the asked size (with quality.supersample = k, the mean of
// the k x k rendered pixels' display-linear views, encoded after; below it with render_scale, the
// rendered pixel under each output pixel). The mapping per stage is
// documented in docs/stages.md.
uniform int uMode;
// Depth, normals and the moments' mean are shown as they are (already display-referred); the
// lit stages and scalars go through the sRGB curve.
bool viewIsLinear() {
    return uMode != kViewLinearDepth && uMode != kViewNormals && uMode != kViewMomentsMean;
}
vec3 viewAt(ivec2 px) {
    if (uMode == kViewLinearDepth) {
        float d = texelFetch(tDepth, px, 0).r;
        // Linear view depth over [near, far] on a log scale so both near and far detail show.
        float z = linearViewDepth(d);
        return vec3(isSky(d) ? 1.0 : clamp(log(z / u.nearPlane) / log(u.farPlane / u.nearPlane), 0.0, 1.0));
    }
    // The moments map has its own (square) resolution: sample it by normalised coordinates.
    vec4 s = uMode == kViewMomentsMean ? textureLod(tInput, (vec2(px) + 0.5) * u.viewport.zw, 0.0)
                                       : texelFetch(tInput, px, 0);
    if (uMode == kViewNormals) {
        if (isSky(texelFetch(tDepth, px, 0).r)) return vec3(0.0);
        return s.xyz * 0.5 + 0.5;
    }
    if (uMode == kViewMomentsMean) {
        // EVSM stores exp(c (2 d - 1)): shown as the depth d it encodes, as VSM's mean is.
        float c = clamp(u.evsmExponent, 1.0, kEvsmMaxExponent);
        return vec3(u.shadowFilter > 0.5 ? 0.5 * (log(max(s.r, 1e-37)) / c + 1.0) : s.r);
    }
    if (uMode == kViewScalar) return vec3(s.r);
    return acesFilm(max(s.rgb, vec3(0.0)) * u.exposure);
}
vec4 shade(ivec2 px) {
    vec3 c;
    // Temporally upscaled frames render below the asked size: each output pixel shows the
    // rendered pixel under its centre.
    if (u.renderScale < 1.0)
        c = viewAt(ivec2((vec2(px) + 0.5) * u.viewport.xy * u.outputSize.zw));
    else
        BODHI_SUPERSAMPLE_MEAN(viewAt, px, c)
    return viewIsLinear() ? srgbPixel(c) : vec4(c, 1.0);
}
BODHI_PASS_MAIN(shade)
