// G-buffer vertex stage: world-space position, TBN and UV for normal and parallax mapping.
layout(location = kAttrPosition) in vec3 aPosition;
layout(location = kAttrNormal) in vec3 aNormal;
layout(location = kAttrUv) in vec2 aUv;
layout(location = kAttrTangent) in vec4 aTangent;

out vec3 vWorld;
out vec3 vNormal;
out vec4 vTangent;
out vec2 vUv;

void main() {
    vWorld = aPosition;  // the loader already applied node transforms
    vNormal = aNormal;
    vTangent = aTangent;
    vUv = aUv;
    gl_Position = u.viewProj * vec4(aPosition, 1.0);
}
