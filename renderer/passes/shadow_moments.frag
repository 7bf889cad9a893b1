// Shadow-map moments of the normalised linear light depth: shadowMomentsFromDepth() in
// ShadingMath.h (shared with any other pass that produces light-space depth).
in float vLightDepth;
layout(location = 0) out vec2 oMoments;
void main() {
    float d = vLightDepth;
    float dx = dFdx(d), dy = dFdy(d);
    oMoments = shadowMomentsFromDepth(d, dx, dy).xy;
}
