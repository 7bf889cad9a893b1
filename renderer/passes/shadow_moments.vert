// Light-space depth for the variance shadow map; UV and COLOR_0 alpha for alpha-tested materials.
layout(location = kAttrPosition) in vec3 aPosition;
layout(location = kAttrUv) in vec2 aUv;
layout(location = kAttrColor) in vec4 aColor;
out float vLightDepth;
out vec2 vUv;
out vec4 vColor;
void main() {
    vec4 lv = u.lightView * vec4(aPosition, 1.0);
    // Linear light depth normalised to [0,1] over the scene's extent along the light.
    vLightDepth = (-lv.z - u.lightNear) * u.lightInvRange;
    vUv = aUv;
    vColor = aColor;
    gl_Position = u.lightViewProj * vec4(aPosition, 1.0);
}
