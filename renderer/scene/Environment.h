#pragma once
// HDR environment: an OpenEXR lat-long map, sanitised (negative, NaN, Inf and > fp16 texels),
// turned into cube faces in OpenGL's face order, convolved into an irradiance map (the diffuse
// ambient) and projected onto 9 SH coefficients (the point lights' sky tint). GL-free.
#include <algorithm>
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
/// irradiance E(n) = sum sh[i] * Y_i(n) (see shIrradiance in ShadingMath.h). Band-limited: on a
/// sky with a sharp horizon it rings (1.8-3.8% mean error on the shipped skies).
std::array<glm::vec3, 9> projectIrradianceSH(const LatLong& env);

/// Brute-force irradiance E(n) = sum over texels of L max(0, n.w) dw, each texel taken at its
/// centre direction with its exact solid angle. Built once per sky, then evaluated per normal.
class IrradianceIntegrator {
public:
    /// maxWidth > 0 first box-filters the sky to at most that many texels across (radiance x
    /// solid angle summed into each coarser texel, so no energy is lost, placed at the luminous
    /// centroid of what it holds, so a sun keeps its direction); 0 takes every texel.
    explicit IrradianceIntegrator(const LatLong& env, int maxWidth = 0);
    glm::vec3 operator()(glm::vec3 n) const;
    int width() const { return mWidth; }
    /// The sky split among `dirs`: each texel's radiance x solid angle added to the direction
    /// nearest to it (a Voronoi partition of the sphere), so the powers sum to the whole sky's.
    std::vector<glm::vec3> directionPowers(const std::vector<glm::vec3>& dirs) const;

private:
    int mWidth = 0;
    // Texel direction and radiance x solid angle, one array per component (padded with zero
    // power to a multiple of kLanes) so the sum runs in kLanes independent lanes.
    static constexpr std::size_t kLanes = 8;
    std::vector<float> mDx, mDy, mDz, mR, mG, mB;
};
/// The same integral over every texel of `env` for one normal (the definition the tests use).
glm::vec3 bruteForceIrradiance(const LatLong& env, glm::vec3 n);

/// The sky's irradiance on the grid of kIrradianceMapColumns x kIrradianceMapRows normals
/// (Shared.h), by brute force over the sky box-filtered to kIrradianceSourceWidth texels across:
/// what the diffuse stage samples bilinearly by normal (irradianceMapUv in ShadingMath.h).
struct IrradianceMap {
    int width = 0, height = 0;      // texels: columns + 1 (the seam repeated), rows
    std::vector<glm::vec3> texels;  // row 0 = the +Y pole
    /// Bilinear lookup at irradianceMapUv(n), as the GPU filters it (the reference's twin).
    glm::vec3 operator()(glm::vec3 n) const;
};
inline constexpr int kIrradianceSourceWidth = 256;
IrradianceMap projectIrradianceMap(const LatLong& env);
/// The same from an integrator already made at kIrradianceSourceWidth (the renderer keeps it
/// for sky occlusion's direction powers: the sky is box-filtered once).
IrradianceMap projectIrradianceMap(const IrradianceIntegrator& integrate);

/// Bilinear lookup at texel coordinates (fx, fy) (texel centres at integers) of a w x h grid,
/// clamped to its edges: the CPU twin of a GL_LINEAR, clamp-to-edge fetch.
template <typename T>
T bilinearClamped(const std::vector<T>& texels, int w, int h, float fx, float fy) {
    fx = std::clamp(fx, 0.0f, float(w - 1));
    fy = std::clamp(fy, 0.0f, float(h - 1));
    const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
    const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
    const float tx = fx - float(x0), ty = fy - float(y0);
    auto at = [&](int x, int y) { return texels[std::size_t(y) * w + x]; };
    return glm::mix(glm::mix(at(x0, y0), at(x1, y0), tx), glm::mix(at(x0, y1), at(x1, y1), tx),
                    ty);
}

/// n unit directions spread evenly over the whole sphere (a Fibonacci spiral: each covers about
/// 4 pi / n steradians); deterministic, so a set is named by its size alone.
std::vector<glm::vec3> sphereDirections(int n);

struct CubeFaces {
    int size = 0;
    std::array<std::vector<glm::vec4>, 6> faces;  // RGBA float, row-major, t = row
};
CubeFaces latLongToCube(const LatLong& env, int size);

}  // namespace bodhi::scene
