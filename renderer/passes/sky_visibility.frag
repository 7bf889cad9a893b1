// Depth only. Alpha-tested materials cut out the same texels as in the G-buffer (alphaCovers()),
// in the BODHI_ALPHA_TEST build (the opaque one keeps early depth testing).
#include "gbuffer_surface.glsl"

in vec2 vUv;
in vec4 vColor;
void main() {
#ifdef BODHI_ALPHA_TEST
    if (!alphaCovers(surfaceAlpha(vUv, dFdx(vUv), dFdy(vUv), vColor), ivec2(gl_FragCoord.xy)))
        discard;
#endif
}
