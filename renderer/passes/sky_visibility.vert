// The scene's depth seen from sky direction uLayer, orthographic over the bounding sphere
// (skyMapCoord, ShadingMath.h): the map sky_occlusion.glsl compares a pixel's depth against.
// UV and COLOR_0 alpha for alpha-tested materials.
layout(location = kAttrPosition) in vec3 aPosition;
layout(location = kAttrUv) in vec2 aUv;
layout(location = kAttrColor) in vec4 aColor;
uniform int uLayer;
out vec2 vUv;
out vec4 vColor;
void main() {
    vec3 m = skyMapCoord(aPosition, so.centreRadius, so.dir[uLayer].xyz, so.tangent[uLayer].xyz,
                         so.bitangent[uLayer].xyz);
    vUv = aUv;
    vColor = aColor;
    gl_Position = vec4(m * 2.0 - 1.0, 1.0);
}
