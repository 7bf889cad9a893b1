// Light-space depth for the variance shadow map.
layout(location = kAttrPosition) in vec3 aPosition;
out float vLightDepth;
void main() {
    vec4 lv = u.lightView * vec4(aPosition, 1.0);
    // Linear light depth normalised to [0,1] over the scene's extent along the light.
    vLightDepth = (-lv.z - u.lightDepth.x) * u.lightDepth.y;
    gl_Position = u.lightViewProj * vec4(aPosition, 1.0);
}
