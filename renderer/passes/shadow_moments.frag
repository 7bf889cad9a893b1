// VSM moments: (d, d^2 + 0.25 (ddx(d)^2 + ddy(d)^2)). The derivative term is the variance of
// a planar depth over the texel footprint and removes most surface acne (Donnelly & Lauritzen).
in float vLightDepth;
layout(location = 0) out vec2 oMoments;
void main() {
    float d = vLightDepth;
    float dx = dFdx(d), dy = dFdy(d);
    oMoments = vec2(d, d * d + 0.25 * (dx * dx + dy * dy));
}
