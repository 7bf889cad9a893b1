// G-buffer fragment stage (hardware raster path). Reads: the interpolated attributes and their
// screen derivatives. Writes: normals, albedo and emissive through shadeSurface() (the emissive
// target is attached only when the scene has emissive or occlusion); depth goes to D24S8.
// Built twice: BODHI_ALPHA_TEST (alpha-tested materials) discards what alphaCovers() rejects; the
// opaque build has no discard, which keeps early depth testing and the implicit derivatives the
// relief-mapped lookups had before (llvmpipe's change once a shader can discard).
#define BODHI_GBUFFER_FRAGMENT
#include "gbuffer_surface.glsl"

in vec3 vWorld;
in vec3 vNormal;
in vec4 vTangent;
in vec2 vUv;
in vec4 vColor;

layout(location = 0) out vec4 oNormal;
layout(location = 1) out vec4 oAlbedo;
layout(location = 2) out vec4 oEmissive;

void main() {
    vec2 dx = dFdx(vUv), dy = dFdy(vUv);
#ifdef BODHI_ALPHA_TEST
    if (!alphaCovers(surfaceAlpha(vUv, dx, dy, vColor), ivec2(gl_FragCoord.xy))) discard;
#endif
    SurfaceIn s = SurfaceIn(vWorld, vNormal, vTangent, vUv, dx, dy, gl_FrontFacing, vColor);
    shadeSurface(s, oNormal, oAlbedo, oEmissive);
}
