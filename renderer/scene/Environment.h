#pragma once
// HDR environment: an OpenEXR lat-long map, sanitised (negative, NaN, Inf and > fp16 texels), turned
// into cube faces in OpenGL's face order and projected onto 9 SH coefficients. GL-free.
#include <array>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace bodhi::scene {

struct LatLong {
    int width = 0, height = 0;
    std::vector<glm::vec3> texels;  // row 0 = up (+Y)
    int clampedTexels = 0;          // how many were negative, non-finite or above fp16 max

    /// Bilinear lookup along a world direction; u wraps around, v clamps.
    glm::vec3 sample(glm::vec3 dir) const;
};

/// Direction <-> lat-long convention: u = atan2(d.x, -d.z) / 2pi + 0.5, v = acos(d.y) / pi.
glm::vec2 dirToLatLongUv(glm::vec3 dir);
glm::vec3 latLongUvToDir(glm::vec2 uv);
/// OpenGL cube-map convention (spec table 8.19): the direction through texel centre (s,t) of `face`
/// (0..5 = +X,-X,+Y,-Y,+Z,-Z); s,t in [0,1], t = 0 is the first row uploaded.
glm::vec3 cubeFaceDir(int face, float s, float t);

/// Reads an EXR (any compression OpenEXR 3 knows, DWAB included). Throws std::runtime_error naming
/// the file. Texels are sanitised here, once, before any filter sees them.
LatLong loadLatLongExr(const std::string& path);
LatLong constantLatLong(glm::vec3 radiance, int width = 64, int height = 32);

/// 9 SH coefficients of radiance, each multiplied by the cosine-lobe convolution A_l, so that
/// irradiance E(n) = sum sh[i] * Y_i(n) (see shIrradiance in ShadingMath.h).
std::array<glm::vec3, 9> projectIrradianceSH(const LatLong& env);
/// Brute-force irradiance E(n) = integral L(w) max(0, n.w) dw over every texel (the reference).
glm::vec3 bruteForceIrradiance(const LatLong& env, glm::vec3 n);

struct CubeFaces {
    int size = 0;
    std::array<std::vector<glm::vec4>, 6> faces;  // RGBA float, row-major, t = row
};
CubeFaces latLongToCube(const LatLong& env, int size);

}  // namespace bodhi::scene
