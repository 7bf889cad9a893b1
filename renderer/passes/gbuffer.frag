// G-buffer fragment stage (hardware raster path). Reads: the interpolated attributes and their
// screen derivatives. Writes: normals and albedo through shadeSurface(); depth goes to D24S8.
#include "gbuffer_surface.glsl"

in vec3 vWorld;
in vec3 vNormal;
in vec4 vTangent;
in vec2 vUv;

layout(location = 0) out vec4 oNormal;
layout(location = 1) out vec4 oAlbedo;

void main() {
    SurfaceIn s = SurfaceIn(vWorld, vNormal, vTangent, vUv, dFdx(vUv), dFdy(vUv), gl_FrontFacing);
    shadeSurface(s, oNormal, oAlbedo);
}
