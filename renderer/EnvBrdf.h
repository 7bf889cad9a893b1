#pragma once
// The split-sum environment BRDF (Karis 2013) of the shared Cook-Torrance (ShadingMath.h): the
// directional albedo of its specular lobe, E(mu, roughness, F0) = integral of cookTorrance(n, v,
// l) over l, is linear in F0 (Schlick): E = F0 A + B. The reflection stage multiplies the sky
// it reads in the mirror direction (prefiltered by roughness) by it. GL-free: the table is made
// here once and uploaded by the pipeline; the tests check it against its own quadrature.
#include <vector>

#include <glm/glm.hpp>

namespace bodhi::render {

/// (A, B) at mu = N.V and `roughness` (GGX alpha, clamped to kMinRoughness), by quadrature
/// over the GGX distribution of half vectors (u1 x u2 stratified samples).
glm::vec2 envBrdf(float mu, float roughness, int samples = 64);

/// The same directional albedo by its definition: midpoint quadrature of cookTorrance over the
/// hemisphere in (cos theta, phi), steps x 2 steps (slow; what the tests check against).
double specularAlbedoByQuadrature(float mu, float roughness, float f0, int steps = 800);

/// (A, B) on a kEnvBrdfSize² grid: mu along x, roughness along y, both from 0 to 1 at texel
/// centres (envBrdfUv in ShadingMath.h), rows from roughness 0 up.
struct EnvBrdfTable {
    int size = 0;
    std::vector<glm::vec2> texels;
    /// Bilinear lookup, as the GPU filters it.
    glm::vec2 operator()(float mu, float roughness) const;
};
EnvBrdfTable envBrdfTable();

}  // namespace bodhi::render
