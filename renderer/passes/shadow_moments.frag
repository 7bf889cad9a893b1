// Shadow-map moments of the normalised linear light depth: shadowMomentsFromDepth() in
// ShadingMath.h (shared with any other pass that produces light-space depth). Alpha-tested
// materials (MASK, BLEND's dither) cut out the same texels as in the G-buffer (alphaCovers()),
// in the BODHI_ALPHA_TEST build (the opaque one keeps early depth testing).
#include "gbuffer_surface.glsl"

in float vLightDepth;
in vec2 vUv;
in vec4 vColor;
// RG32F for VSM, RGBA32F for EVSM: the attachment keeps the components it has.
layout(location = 0) out vec4 oMoments;
void main() {
    float d = vLightDepth;
    float dx = dFdx(d), dy = dFdy(d);  // before any discard: derivatives need the whole quad
#ifdef BODHI_ALPHA_TEST
    if (!alphaCovers(surfaceAlpha(vUv, dFdx(vUv), dFdy(vUv), vColor), ivec2(gl_FragCoord.xy)))
        discard;
#endif
    oMoments = shadowMomentsFromDepth(d, dx, dy, u.shadowFilter, u.evsmExponent);
}
