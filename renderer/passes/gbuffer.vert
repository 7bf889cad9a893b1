// G-buffer vertex stage: world-space position, TBN, UV and COLOR_0 (when the scene has it) for
// the material and the alpha test.
layout(location = kAttrPosition) in vec3 aPosition;
layout(location = kAttrNormal) in vec3 aNormal;
layout(location = kAttrUv) in vec2 aUv;
layout(location = kAttrTangent) in vec4 aTangent;
layout(location = kAttrColor) in vec4 aColor;

out vec3 vWorld;
out vec3 vNormal;
out vec4 vTangent;
out vec2 vUv;
out vec4 vColor;

void main() {
    vWorld = aPosition;  // the loader already applied node transforms
    vNormal = aNormal;
    vTangent = aTangent;
    vUv = aUv;
    vColor = aColor;
    gl_Position = u.viewProj * vec4(aPosition, 1.0);
}
