#include <algorithm>
#include <cmath>

#include "accuracy/Reference.h"

namespace bodhi::accuracy {
namespace {
constexpr float kPi = 3.14159265358979f;
}

IrradianceTable::IrradianceTable(const scene::LatLong& env, int width, int height)
    : mWidth(width), mHeight(std::max(height, 2)), mTable(std::size_t(width) * mHeight) {
    // Brute force on a box-filtered copy: the cosine lobe is so smooth that this changes E by
    // far less than the table interpolation does, and the error check below compares against
    // the integral over every texel anyway. Nodes: column x at u = x / width (wrapping), row y
    // at v = y / (height - 1), so the poles are nodes: a texel-centred grid would clamp a normal
    // at the zenith (every flat floor) to a row beside it, off by up to 4% under a low sun.
    const scene::IrradianceIntegrator coarse(env, 512);
    parallelFor(mHeight, 2, "sky irradiance table (brute force)", [&](int y) {
        for (int x = 0; x < width; ++x)
            mTable[std::size_t(y) * width + x] =
                coarse(scene::latLongUvToDir({float(x) / width, float(y) / float(mHeight - 1)}));
    });
    // Checked at the six axis directions (the faces of boxes, the poles) and random normals.
    const scene::IrradianceIntegrator full(env);
    std::vector<glm::vec3> normals = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                      {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
    Rng rng(12345);
    for (int i = 0; i < 250; ++i) {
        float z = 2.0f * rng.uniform() - 1.0f, phi = 2.0f * kPi * rng.uniform();
        float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
        normals.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
    }
    double num = 0.0, den = 0.0;
    for (glm::vec3 n : normals) {
        glm::vec3 exact = full(n), approx = (*this)(n);
        for (int c = 0; c < 3; ++c) {
            num += std::abs(double(approx[c]) - exact[c]);
            den += exact[c];
            if (exact[c] > 1e-6f)
                mMaxRelError =
                    std::max(mMaxRelError, double(std::abs(approx[c] - exact[c]) / exact[c]));
        }
    }
    mMeanRelError = den > 0.0 ? num / den : 0.0;
}

glm::vec3 IrradianceTable::operator()(glm::vec3 n) const {
    glm::vec2 uv = scene::dirToLatLongUv(n);
    float fx = uv.x * mWidth, fy = std::clamp(uv.y * (mHeight - 1), 0.0f, float(mHeight - 1));
    int x0 = int(std::floor(fx)), y0 = std::min(int(fy), mHeight - 2);
    float tx = fx - float(x0), ty = fy - float(y0);
    auto at = [&](int x, int y) {
        x = ((x % mWidth) + mWidth) % mWidth;
        return mTable[std::size_t(y) * mWidth + x];
    };
    return glm::mix(glm::mix(at(x0, y0), at(x0 + 1, y0), tx),
                    glm::mix(at(x0, y0 + 1), at(x0 + 1, y0 + 1), tx), ty);
}

}  // namespace bodhi::accuracy
