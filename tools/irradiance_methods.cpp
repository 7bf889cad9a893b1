// The table of docs/accuracy.md, "SH diffuse within 1%": the diffuse stage's relative MAE of
// each way of computing the sky's irradiance, on every shipped sky, over the default scene and
// the stress scenes. Not built by default:
//   cmake --build build --target bodhi_irradiance_methods
//   build/tools/bodhi_irradiance_methods [--size 320x180] [--skies a,b] [--scenes default,thin]
// The renderer's method (the irradiance map) is scored as `bodhi reference` scores it, through
// the GPU. The others are scored on the CPU at the same pixels with the same weights: each
// pixel's albedo is recovered from the GPU's diffuse as diffuse / E_map (per channel), and a
// method's error is sum albedo |E_method - E_ref| / sum albedo E_ref, E_ref being the
// reference's brute-force table. The map's CPU twin is listed too, as a check on that recovery.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "accuracy/Evaluation.h"
#include "accuracy/StressScenes.h"
#include "core/Paths.h"
#include "renderer/gpu/ShadingMath.h"

using namespace bodhi;
using accuracy::Image;

namespace {
constexpr double kPi = 3.14159265358979323846;

double factorial(int n) {
    double r = 1;
    for (int i = 2; i <= n; ++i) r *= i;
    return r;
}

// Associated Legendre P_l^m(x) by the standard recurrence (Condon-Shortley phase).
double legendre(int l, int m, double x) {
    double pmm = 1.0;
    if (m > 0) {
        const double s = std::sqrt((1 - x) * (1 + x));
        double f = 1.0;
        for (int i = 1; i <= m; ++i, f += 2) pmm *= -f * s;
    }
    if (l == m) return pmm;
    double pmm1 = x * (2 * m + 1) * pmm;
    for (int ll = m + 2; ll <= l; ++ll) {
        const double p = ((2 * ll - 1) * x * pmm1 - (ll + m - 1) * pmm) / (ll - m);
        pmm = pmm1;
        pmm1 = p;
    }
    return pmm1;
}

// Real orthonormal SH up to band L (index l^2 + l + m), pole on +Y (any axis gives the same
// band-limited function).
std::vector<double> shBasis(int L, glm::dvec3 d) {
    std::vector<double> out((L + 1) * (L + 1));
    const double phi = std::atan2(d.x, d.z);
    for (int l = 0; l <= L; ++l)
        for (int m = -l; m <= l; ++m) {
            const int am = std::abs(m);
            const double k =
                std::sqrt((2 * l + 1) / (4 * kPi) * factorial(l - am) / factorial(l + am));
            const double p = legendre(l, am, d.y);
            out[l * l + l + m] = m == 0  ? k * p
                                 : m > 0 ? std::sqrt(2.0) * k * std::cos(m * phi) * p
                                         : std::sqrt(2.0) * k * std::sin(am * phi) * p;
        }
    return out;
}

// Zonal coefficients of the clamped cosine (Ramamoorthi & Hanrahan 2001, eq. 8).
double cosineLobe(int l) {
    if (l == 0) return kPi;
    if (l == 1) return 2 * kPi / 3;
    if (l % 2) return 0.0;
    const double sign = (l / 2 - 1) % 2 ? -1.0 : 1.0;
    return 2 * kPi * sign / ((l + 2) * (l - 1)) * factorial(l) /
           (std::pow(2.0, l) * factorial(l / 2) * factorial(l / 2));
}

// Irradiance from SH of radiance up to band L, band l scaled by window(l).
struct ShIrradiance {
    int L;
    std::vector<glm::dvec3> c;
    ShIrradiance(const scene::LatLong& e, int bands, const std::function<double(int)>& window)
        : L(bands), c((bands + 1) * (bands + 1), glm::dvec3(0.0)) {
        for (int y = 0; y < e.height; ++y) {
            const double dw = (2 * kPi / e.width) *
                              (std::cos(kPi * y / e.height) - std::cos(kPi * (y + 1) / e.height));
            for (int x = 0; x < e.width; ++x) {
                const glm::dvec3 d(
                    scene::latLongUvToDir({(x + 0.5f) / e.width, (y + 0.5f) / e.height}));
                const auto b = shBasis(L, d);
                const glm::dvec3 lw = glm::dvec3(e.texels[std::size_t(y) * e.width + x]) * dw;
                for (std::size_t i = 0; i < b.size(); ++i) c[i] += lw * b[i];
            }
        }
        for (int l = 0; l <= L; ++l)
            for (int m = -l; m <= l; ++m) c[l * l + l + m] *= cosineLobe(l) * window(l);
    }
    glm::vec3 operator()(glm::vec3 n) const {
        const auto b = shBasis(L, glm::dvec3(n));
        glm::dvec3 e(0.0);
        for (std::size_t i = 0; i < b.size(); ++i) e += c[i] * b[i];
        return glm::vec3(glm::max(e, glm::dvec3(0.0)));
    }
};

struct Method {
    std::string name;
    std::function<glm::vec3(glm::vec3)> irradiance;
    double seconds;  // to build it from the sky, one thread
};

std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream in(s);
    for (std::string item; std::getline(in, item, ',');)
        if (!item.empty()) out.push_back(item);
    return out;
}

template <class F>
double seconds(F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
    int width = 320, height = 180;
    std::vector<std::string> skies = {"forest", "city",   "courtyard", "interior",
                                      "night",  "studio", "sunrise",   "sunset"};
    std::vector<std::string> scenes = {"default", "stacked", "thin", "grazing"};
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i], v = argv[i + 1];
        if (a == "--size" && std::sscanf(v.c_str(), "%dx%d", &width, &height) == 2) continue;
        if (a == "--skies")
            skies = split(v);
        else if (a == "--scenes")
            scenes = split(v);
        else {
            std::fprintf(stderr, "usage: %s [--size WxH] [--skies a,b] [--scenes a,b]\n", argv[0]);
            return 2;
        }
    }
    const std::string assetDir = render::resolveAssetDir("", core::dataDir());
    std::printf("scene,sky,method,diffuse_rel_mae,build_seconds\n");
    for (const std::string& sceneName : scenes) {
        accuracy::SceneCase sc;
        sc.name = sceneName;
        sc.desc.width = width;
        sc.desc.height = height;
        if (sceneName != "default") {
            const std::string path =
                (std::filesystem::temp_directory_path() / ("bodhi-irr-" + sceneName + ".glb"))
                    .string();
            accuracy::writeStressScene(sceneName, path);
            sc = accuracy::stressSceneCase(sceneName, path, sc.desc);
        }
        render::RendererOptions opts;
        opts.scenePath = sc.scenePath;
        opts.log = false;
        render::Renderer renderer(opts);
        for (const std::string& sky : skies) {
            sc.desc.sky = sky;
            accuracy::ReferenceOptions ro;
            ro.aoRays = 1;  // the AO truth is not wanted here
            ro.progress = false;
            accuracy::Evaluator ev(renderer, sc, assetDir, ro);
            const auto frame = ev.render(sc.desc);
            const accuracy::TermErrors gpu = ev.score(frame, sc.desc.quality);
            std::printf("%s,%s,map (GPU, shipped),%.5f,\n", sceneName.c_str(), sky.c_str(),
                        gpu.diffuseRelMae);
            const scene::LatLong& env = ev.sky();
            std::vector<Method> methods;
            std::array<glm::vec3, 9> sh9;
            double t = seconds([&] { sh9 = scene::projectIrradianceSH(env); });
            methods.push_back({"SH9 (order 2)",
                               [sh9](glm::vec3 n) {
                                   gpu::vec4 s[9];
                                   for (int i = 0; i < 9; ++i) s[i] = gpu::vec4(sh9[i], 0.0f);
                                   return gpu::shIrradiance(s, n);
                               },
                               t});
            for (int L : {4, 6, 8}) {
                std::shared_ptr<ShIrradiance> sh;
                t = seconds(
                    [&] { sh = std::make_shared<ShIrradiance>(env, L, [](int) { return 1.0; }); });
                methods.push_back(
                    {"SH order " + std::to_string(L), [sh](glm::vec3 n) { return (*sh)(n); }, t});
            }
            {
                // Hanning window of width 4 (Sloan 2008's "deringing" family) and Lanczos sigma.
                auto hann = std::make_shared<ShIrradiance>(env, 2, [](int l) {
                    return l == 0 ? 1.0 : std::pow(std::cos(kPi * l / 8.0), 2);
                });
                methods.push_back(
                    {"SH9 Hanning w=4", [hann](glm::vec3 n) { return (*hann)(n); }, 0.0});
                auto lanczos = std::make_shared<ShIrradiance>(env, 2, [](int l) {
                    return l == 0 ? 1.0 : std::sin(kPi * l / 3.0) / (kPi * l / 3.0);
                });
                methods.push_back(
                    {"SH9 Lanczos", [lanczos](glm::vec3 n) { return (*lanczos)(n); }, 0.0});
            }
            const scene::IrradianceMap& map = ev.irradianceMap();
            t = seconds([&] { (void)scene::projectIrradianceMap(env); });
            methods.push_back({"map (CPU twin)", [&map](glm::vec3 n) { return map(n); }, t});
            const Image diffuse = accuracy::stageImage(frame, core::Stage::Diffuse, 3);
            const accuracy::GBuffer& g = ev.gbuffer();
            const Image& eRef = ev.reference().irradiance;
            for (const Method& m : methods) {
                double num = 0.0, den = 0.0;
                for (std::size_t p = 0; p < diffuse.pixels(); ++p) {
                    if (!g.geometry[p]) continue;
                    const glm::vec3 eMap = map(g.normal[p]), e = m.irradiance(g.normal[p]);
                    for (int c = 0; c < 3; ++c) {
                        if (eMap[c] <= 1e-4f) continue;  // as diffuseTruth: albedo unknown
                        const double albedo = diffuse.data[p * 3 + c] / eMap[c];
                        num += albedo * std::abs(double(e[c]) - eRef.data[p * 3 + c]);
                        den += albedo * eRef.data[p * 3 + c];
                    }
                }
                std::printf("%s,%s,%s,%.5f,%.3f\n", sceneName.c_str(), sky.c_str(), m.name.c_str(),
                            den > 0 ? num / den : 0.0, m.seconds);
            }
            std::fflush(stdout);
        }
    }
    return 0;
}
