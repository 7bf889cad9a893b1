#pragma once
// The glTF 2.0 metallic-roughness BRDF as its specification writes it (Appendix B, "BRDF
// Implementation"), for the path-traced truth. Written here from the specification, not taken
// from the renderer's shading code, so the truth does not contain the approximations it scores
// (tests/accuracy/IndependenceTest.cpp checks that the truth calls none of them):
//   material       = mix(dielectric_brdf, metal_brdf, metallic)
//   dielectric     = fresnel_mix(F0 = dielectricF0, base = Lambert(baseColor), layer = specular)
//   metal          = conductor_fresnel(F0 = baseColor, specular)
//   specular       = V_GGX * D_GGX, alpha = perceptual roughness squared
//   D_GGX          = alpha^2 / (pi ((N.H)^2 (alpha^2 - 1) + 1)^2)
//   V_GGX          = G / (4 |N.L| |N.V|), G the separable Smith form G1(L) G1(V)
//   F (Schlick)    = F0 + (1 - F0) (1 - |V.H|)^5
// The glTF default dielectric F0 is 0.04 (IOR 1.5); Bodhi's own materials carry their own.
#include <glm/glm.hpp>

namespace bodhi::accuracy::gltf {

inline constexpr float kPi = 3.14159265358979f;
/// GGX alpha below which the lobe is treated as this narrow: keeps D finite in float for an
/// ideal mirror. A truth parameter, far below any material the scenes use.
inline constexpr float kMinAlpha = 1e-3f;

/// What the BRDF needs at one surface point (after textures).
struct Material {
    glm::vec3 baseColor{1.0f};
    float metallic = 0.0f;
    float alpha = 0.25f;  ///< GGX alpha: the square of glTF's perceptual roughness
    float dielectricF0 = 0.04f;
};

/// Trowbridge-Reitz (GGX) normal distribution; 0 for N.H <= 0.
float distribution(float nh, float alpha);
/// Smith's masking of one direction for GGX, Lambda(theta) = (-1 + sqrt(1 + alpha^2 tan^2)) / 2.
float smithLambda(float cosTheta, float alpha);
/// The specification's V_GGX in its closed form:
/// 1 / ((|N.L| + sqrt(a^2 + (1 - a^2) N.L^2)) (|N.V| + sqrt(a^2 + (1 - a^2) N.V^2))).
/// (The tests check it against G1 = 1 / (1 + smithLambda) of each direction.)
float visibility(float nl, float nv, float alpha);
/// Schlick's Fresnel of one channel.
float schlick(float f0, float vh);

/// The BRDF times N.L for unit n, v, l (v and l leave the surface); 0 below the horizon of n.
glm::vec3 evaluate(const Material& m, glm::vec3 n, glm::vec3 v, glm::vec3 l);
/// The diffuse and specular parts apart (evaluate() is their sum).
void evaluateParts(const Material& m, glm::vec3 n, glm::vec3 v, glm::vec3 l, glm::vec3& diffuse,
                   glm::vec3& specular);

/// Importance sampling: with probability `specularWeight` a GGX half vector drawn from
/// D(h) (N.H) and reflected, else a cosine-weighted direction. u0, u1, u2 uniform in [0, 1).
glm::vec3 sample(const Material& m, glm::vec3 n, glm::vec3 v, float specularWeight, float u0,
                 float u1, float u2);
/// Density in solid angle of sample()'s mixture.
float pdf(const Material& m, glm::vec3 n, glm::vec3 v, glm::vec3 l, float specularWeight);
/// The share of samples sample() should give the specular lobe at this view (its Fresnel weight
/// against the diffuse albedo), in [0.1, 0.9]; 1 for a pure metal.
float specularWeight(const Material& m, glm::vec3 n, glm::vec3 v);

/// The directional albedo (the integral of evaluate() over l) at view cosine nv, by midpoint
/// quadrature over the half vector (theta_h on a grid that follows the GGX lobe, phi_h), an
/// integral independent of sample(): the second formulation the furnace tests check against.
glm::vec3 directionalAlbedo(const Material& m, float nv, int thetaSteps = 512, int phiSteps = 256);

}  // namespace bodhi::accuracy::gltf
