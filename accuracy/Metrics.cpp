#include "accuracy/Metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>

#include <glm/glm.hpp>

#include "renderer/gpu/ShadingMath.h"

namespace bodhi::accuracy {
namespace {

void requireSameShape(const Image& a, const Image& b) {
    if (a.width != b.width || a.height != b.height || a.channels != b.channels)
        throw std::invalid_argument("metrics: images differ in size or channel count");
}

template <class Fn>
double meanOver(const Image& a, const Image& b, const Mask& mask, Fn&& perValue) {
    requireSameShape(a, b);
    if (!mask.empty() && mask.size() != a.pixels())
        throw std::invalid_argument("metrics: mask size differs from the image");
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t p = 0; p < a.pixels(); ++p) {
        if (!mask.empty() && !mask[p]) continue;
        for (int c = 0; c < a.channels; ++c) {
            std::size_t i = p * a.channels + c;
            sum += perValue(double(a.data[i]) - double(b.data[i]));
            ++n;
        }
    }
    return n ? sum / double(n) : 0.0;
}

constexpr int kSsimRadius = 5;  // 11x11: skimage's truncate 3.5 * sigma 1.5, rounded
constexpr double kSsimSigma = 1.5;

std::array<double, 2 * kSsimRadius + 1> gaussianWeights() {
    std::array<double, 2 * kSsimRadius + 1> w{};
    double sum = 0.0;
    for (int i = -kSsimRadius; i <= kSsimRadius; ++i)
        sum += w[i + kSsimRadius] = std::exp(-0.5 * i * i / (kSsimSigma * kSsimSigma));
    for (double& x : w) x /= sum;
    return w;
}

// Separable Gaussian of one channel, evaluated only where the window fits (the "valid" region).
std::vector<double> blurValid(const std::vector<double>& src, int w, int h) {
    static const auto g = gaussianWeights();
    int vw = w - 2 * kSsimRadius, vh = h - 2 * kSsimRadius;
    std::vector<double> rows(std::size_t(vw) * h), out(std::size_t(vw) * vh);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < vw; ++x) {
            double s = 0.0;
            for (int k = 0; k <= 2 * kSsimRadius; ++k) s += g[k] * src[std::size_t(y) * w + x + k];
            rows[std::size_t(y) * vw + x] = s;
        }
    for (int y = 0; y < vh; ++y)
        for (int x = 0; x < vw; ++x) {
            double s = 0.0;
            for (int k = 0; k <= 2 * kSsimRadius; ++k)
                s += g[k] * rows[std::size_t(y + k) * vw + x];
            out[std::size_t(y) * vw + x] = s;
        }
    return out;
}

// ---- LDR-FLIP (Andersson et al. 2020). Every constant below is the paper's. ----

using Plane = std::vector<float>;

// Contrast sensitivity of one opponent channel as a sum of two Gaussians in frequency,
// a1 exp(-b1 f^2) + a2 exp(-b2 f^2) (f in cycles per degree); its spatial filter is
// a1 sqrt(pi / b1) exp(-pi^2 x^2 / b1) + the same of a2, b2 (x in degrees).
struct Csf {
    double a1, b1, a2, b2;
};
constexpr Csf kCsfAchromatic{1.0, 0.0047, 0.0, 1e-5};
constexpr Csf kCsfRedGreen{1.0, 0.0053, 0.0, 1e-5};
constexpr Csf kCsfBlueYellow{34.1, 0.04, 13.5, 0.025};
constexpr double kCsfWidestB = 0.04;     // the widest Gaussian sets every CSF filter's radius
constexpr double kFlipQc = 0.7;          // colour error exponent
constexpr double kFlipPc = 0.4;          // knee of the colour error's compression ...
constexpr double kFlipPt = 0.95;         // ... and the value it maps to
constexpr double kFlipQf = 0.5;          // feature error exponent
constexpr double kFeatureWidth = 0.082;  // degrees; the feature filters' sigma is half of it

// Linear sRGB (D65) to XYZ and back (written by rows; GLM is column-major); the white is
// RGB (1, 1, 1).
const glm::dmat3 kRgbToXyz = glm::transpose(glm::dmat3(0.4124564, 0.3575761, 0.1804375,  //
                                                       0.2126729, 0.7151522, 0.0721750,  //
                                                       0.0193339, 0.1191920, 0.9503041));
const glm::dmat3 kXyzToRgb = glm::inverse(kRgbToXyz);
const glm::dvec3 kWhiteXyz = kRgbToXyz * glm::dvec3(1.0);

// Linear RGB to CIELab (D65 white) with the Hunt adjustment: chroma scales with lightness
// (a*, b* times 0.01 L*), as colours look less saturated the darker they are.
glm::dvec3 huntLab(glm::dvec3 rgb) {
    const glm::dvec3 t = kRgbToXyz * rgb / kWhiteXyz;
    glm::dvec3 f;
    for (int i = 0; i < 3; ++i) {
        constexpr double d = 6.0 / 29.0;
        f[i] = t[i] > d * d * d ? std::cbrt(t[i]) : t[i] / (3.0 * d * d) + 4.0 / 29.0;
    }
    const double l = 116.0 * f.y - 16.0;
    return {l, 0.01 * l * 500.0 * (f.x - f.y), 0.01 * l * 200.0 * (f.y - f.z)};
}

// HyAB: city-block in lightness, Euclidean in chroma (large colour differences are judged so).
double hyab(glm::dvec3 p, glm::dvec3 q) {
    return std::abs(p.x - q.x) + std::hypot(p.y - q.y, p.z - q.z);
}

// 1-D convolution along rows, edges replicated.
Plane convolveRows(const Plane& src, int w, int h, const std::vector<float>& k) {
    const int r = int(k.size() / 2);
    Plane out(src.size());
    std::vector<float> row(std::size_t(w) + 2 * r);
    for (int y = 0; y < h; ++y) {
        const float* s = &src[std::size_t(y) * w];
        for (int i = 0; i < w + 2 * r; ++i) row[i] = s[std::clamp(i - r, 0, w - 1)];
        float* o = &out[std::size_t(y) * w];
        for (int x = 0; x < w; ++x) {
            float acc = 0.0f;
            for (std::size_t j = 0; j < k.size(); ++j) acc += k[j] * row[x + j];
            o[x] = acc;
        }
    }
    return out;
}

// 1-D convolution along columns, edges replicated; accumulates whole rows (cache friendly).
Plane convolveColumns(const Plane& src, int w, int h, const std::vector<float>& k) {
    const int r = int(k.size() / 2);
    Plane out(src.size(), 0.0f);
    for (int y = 0; y < h; ++y) {
        float* o = &out[std::size_t(y) * w];
        for (std::size_t j = 0; j < k.size(); ++j) {
            const float* s = &src[std::size_t(std::clamp(y + int(j) - r, 0, h - 1)) * w];
            const float kj = k[j];
            for (int x = 0; x < w; ++x) o[x] += kj * s[x];
        }
    }
    return out;
}

// Samples of exp(-pi^2 x^2 / b) at whole pixels, x in degrees.
std::vector<double> csfGaussian(double b, int radius, double ppd) {
    std::vector<double> g(2 * radius + 1);
    for (int i = -radius; i <= radius; ++i) {
        const double x = i / ppd;
        g[i + radius] = std::exp(-std::numbers::pi * std::numbers::pi * x * x / b);
    }
    return g;
}

// The CSF filter of one channel. Its 2-D kernel, sum_i a_i sqrt(pi / b_i) g_i(x) g_i(y),
// normalised to sum 1, is a weighted sum of separable Gaussians: filtered one at a time.
Plane csfFilter(const Plane& src, int w, int h, const Csf& csf, double ppd) {
    const int radius = int(std::ceil(
        3.0 * std::sqrt(kCsfWidestB / (2.0 * std::numbers::pi * std::numbers::pi)) * ppd));
    struct Term {
        double weight;
        std::vector<double> g;
    };
    std::vector<Term> terms;
    double total = 0.0;
    for (auto [a, b] : {std::pair{csf.a1, csf.b1}, std::pair{csf.a2, csf.b2}}) {
        if (a == 0.0) continue;
        Term t{a * std::sqrt(std::numbers::pi / b), csfGaussian(b, radius, ppd)};
        double sum = 0.0;
        for (double v : t.g) sum += v;
        total += t.weight * sum * sum;
        terms.push_back(std::move(t));
    }
    Plane out(src.size(), 0.0f);
    for (const Term& t : terms) {
        // Split the term's weight evenly over its two passes.
        const double scale = std::sqrt(t.weight / total);
        std::vector<float> k(t.g.size());
        for (std::size_t i = 0; i < k.size(); ++i) k[i] = float(t.g[i] * scale);
        const Plane f = convolveColumns(convolveRows(src, w, h, k), w, h, k);
        for (std::size_t i = 0; i < out.size(); ++i) out[i] += f[i];
    }
    return out;
}

// Hunt-adjusted Lab of an image as the viewer sees it: sRGB -> linear -> YCxCz, each opponent
// channel CSF-filtered, back to linear RGB clamped to [0, 1]. Also returns the unfiltered
// luminance normalised by the white (the feature detectors' input).
struct Perceived {
    std::array<Plane, 3> lab;
    Plane luminance;
};

Perceived perceive(const Image& img, double ppd) {
    const int w = img.width, h = img.height;
    const std::size_t n = img.pixels();
    std::array<Plane, 3> ycxcz{Plane(n), Plane(n), Plane(n)};
    Perceived p;
    p.luminance.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const float* v = &img.data[i * img.channels];
        glm::dvec3 rgb;
        for (int c = 0; c < 3; ++c)
            rgb[c] = gpu::srgbToLinear(std::clamp(v[img.channels >= 3 ? c : 0], 0.0f, 1.0f));
        const glm::dvec3 xyz = kRgbToXyz * rgb / kWhiteXyz;
        ycxcz[0][i] = float(116.0 * xyz.y - 16.0);
        ycxcz[1][i] = float(500.0 * (xyz.x - xyz.y));
        ycxcz[2][i] = float(200.0 * (xyz.y - xyz.z));
        p.luminance[i] = float(xyz.y);
    }
    ycxcz[0] = csfFilter(ycxcz[0], w, h, kCsfAchromatic, ppd);
    ycxcz[1] = csfFilter(ycxcz[1], w, h, kCsfRedGreen, ppd);
    ycxcz[2] = csfFilter(ycxcz[2], w, h, kCsfBlueYellow, ppd);
    for (auto& c : p.lab) c.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double y = (ycxcz[0][i] + 16.0) / 116.0;
        const glm::dvec3 xyz =
            glm::dvec3(y + ycxcz[1][i] / 500.0, y, y - ycxcz[2][i] / 200.0) * kWhiteXyz;
        const glm::dvec3 lab = huntLab(glm::clamp(kXyzToRgb * xyz, 0.0, 1.0));
        for (int c = 0; c < 3; ++c) p.lab[c][i] = float(lab[c]);
    }
    return p;
}

// The feature detectors: a Gaussian (sigma = half the feature width, in pixels) and its first
// and second derivatives, the derivatives' positive and negative lobes each normalised to +-1.
struct FeatureKernels {
    std::vector<float> smooth, edge, point;
};

FeatureKernels featureKernels(double ppd) {
    const double sigma = 0.5 * kFeatureWidth * ppd;
    const int radius = int(std::ceil(3.0 * sigma));
    std::vector<double> g, dg, ddg;
    for (int i = -radius; i <= radius; ++i) {
        const double x = i, e = std::exp(-x * x / (2.0 * sigma * sigma));
        g.push_back(e);
        dg.push_back(-x / (sigma * sigma) * e);
        ddg.push_back((x * x / (sigma * sigma) - 1.0) / (sigma * sigma) * e);
    }
    auto normalised = [](const std::vector<double>& k, bool lobes) {
        double pos = 0.0, neg = 0.0;
        for (double v : k) (v > 0 ? pos : neg) += v;
        std::vector<float> out(k.size());
        for (std::size_t i = 0; i < k.size(); ++i)
            out[i] = float(!lobes ? k[i] / pos : k[i] > 0 ? k[i] / pos : k[i] / -neg);
        return out;
    };
    return {normalised(g, false), normalised(dg, true), normalised(ddg, true)};
}

// Edge and point strength of the luminance: |(d/dx, d/dy) of the smoothed image| and the same of
// the second derivatives. Each 2-D kernel is a derivative along one axis times the Gaussian
// along the other, so it separates.
std::pair<Plane, Plane> features(const Plane& lum, int w, int h, const FeatureKernels& k) {
    const Plane rowSmooth = convolveRows(lum, w, h, k.smooth);
    const Plane rowEdge = convolveRows(lum, w, h, k.edge);
    const Plane rowPoint = convolveRows(lum, w, h, k.point);
    const Plane ex = convolveColumns(rowEdge, w, h, k.smooth);
    const Plane ey = convolveColumns(rowSmooth, w, h, k.edge);
    const Plane px = convolveColumns(rowPoint, w, h, k.smooth);
    const Plane py = convolveColumns(rowSmooth, w, h, k.point);
    Plane edges(lum.size()), points(lum.size());
    for (std::size_t i = 0; i < lum.size(); ++i) {
        edges[i] = std::hypot(ex[i], ey[i]);
        points[i] = std::hypot(px[i], py[i]);
    }
    return {edges, points};
}

}  // namespace

double mae(const Image& a, const Image& b, const Mask& mask) {
    return meanOver(a, b, mask, [](double d) { return std::abs(d); });
}

double rmse(const Image& a, const Image& b, const Mask& mask) {
    return std::sqrt(meanOver(a, b, mask, [](double d) { return d * d; }));
}

double psnr(const Image& a, const Image& b, double peak) {
    double mse = meanOver(a, b, {}, [](double d) { return d * d; });
    if (mse <= 0.0) return std::numeric_limits<double>::infinity();
    return 10.0 * std::log10(peak * peak / mse);
}

double ssim(const Image& a, const Image& b, double dataRange) {
    requireSameShape(a, b);
    if (a.width < 2 * kSsimRadius + 1 || a.height < 2 * kSsimRadius + 1)
        throw std::invalid_argument("ssim: images must be at least 11x11");
    const double c1 = (0.01 * dataRange) * (0.01 * dataRange);
    const double c2 = (0.03 * dataRange) * (0.03 * dataRange);
    const int w = a.width, h = a.height;
    double total = 0.0;
    for (int c = 0; c < a.channels; ++c) {
        std::vector<double> x(a.pixels()), y(a.pixels()), xx(a.pixels()), yy(a.pixels()),
            xy(a.pixels());
        for (std::size_t p = 0; p < a.pixels(); ++p) {
            x[p] = a.data[p * a.channels + c];
            y[p] = b.data[p * b.channels + c];
            xx[p] = x[p] * x[p];
            yy[p] = y[p] * y[p];
            xy[p] = x[p] * y[p];
        }
        auto mx = blurValid(x, w, h), my = blurValid(y, w, h), mxx = blurValid(xx, w, h),
             myy = blurValid(yy, w, h), mxy = blurValid(xy, w, h);
        double sum = 0.0;
        for (std::size_t i = 0; i < mx.size(); ++i) {
            double vx = mxx[i] - mx[i] * mx[i], vy = myy[i] - my[i] * my[i];
            double cov = mxy[i] - mx[i] * my[i];
            sum += ((2 * mx[i] * my[i] + c1) * (2 * cov + c2)) /
                   ((mx[i] * mx[i] + my[i] * my[i] + c1) * (vx + vy + c2));
        }
        total += sum / double(mx.size());
    }
    return total / a.channels;
}

Image flipMap(const Image& reference, const Image& test, double pixelsPerDegree) {
    requireSameShape(reference, test);
    if (reference.channels != 1 && reference.channels < 3)
        throw std::invalid_argument("flip: images must be grey, RGB or RGBA");
    if (!(pixelsPerDegree >= 1.0 && pixelsPerDegree <= 1000.0))
        throw std::invalid_argument("flip: pixels per degree must be in [1, 1000]");
    const int w = reference.width, h = reference.height;
    const Perceived ref = perceive(reference, pixelsPerDegree);
    const Perceived tst = perceive(test, pixelsPerDegree);
    // The largest colour difference the compression is scaled by: Hunt-adjusted green vs blue.
    const double cmax = std::pow(hyab(huntLab({0, 1, 0}), huntLab({0, 0, 1})), kFlipQc);
    const FeatureKernels kernels = featureKernels(pixelsPerDegree);
    const auto [refEdges, refPoints] = features(ref.luminance, w, h, kernels);
    const auto [tstEdges, tstPoints] = features(tst.luminance, w, h, kernels);
    Image out(w, h, 1);
    for (std::size_t i = 0; i < out.pixels(); ++i) {
        const double d = std::pow(hyab({ref.lab[0][i], ref.lab[1][i], ref.lab[2][i]},
                                       {tst.lab[0][i], tst.lab[1][i], tst.lab[2][i]}),
                                  kFlipQc);
        // Small differences are spread over [0, pt), large ones compressed into [pt, 1].
        const double knee = kFlipPc * cmax;
        const double colour =
            std::min(1.0, d < knee ? d / knee * kFlipPt
                                   : kFlipPt + (d - knee) / (cmax - knee) * (1.0 - kFlipPt));
        // At most 1 (each strength is at most sqrt 2); min() keeps float rounding there.
        const double feature =
            std::min(1.0, std::pow(std::max(std::abs(refEdges[i] - tstEdges[i]),
                                            std::abs(refPoints[i] - tstPoints[i])) /
                                       std::numbers::sqrt2,
                                   kFlipQf));
        // A feature difference lifts the colour error towards 1.
        out.data[i] = float(std::pow(colour, 1.0 - feature));
    }
    return out;
}

double flip(const Image& reference, const Image& test, double pixelsPerDegree) {
    return mean(flipMap(reference, test, pixelsPerDegree));
}

double mean(const Image& img) {
    double sum = 0.0;
    for (float v : img.data) sum += v;
    return img.data.empty() ? 0.0 : sum / double(img.data.size());
}

ShadowCounts shadowMisclassification(const Image& truth, const Image& estimate, float threshold,
                                     const Mask& mask) {
    if (truth.width != estimate.width || truth.height != estimate.height)
        throw std::invalid_argument("shadowMisclassification: images differ in size");
    ShadowCounts counts;
    for (std::size_t p = 0; p < truth.pixels(); ++p) {
        if (!mask.empty() && !mask[p]) continue;
        ++counts.counted;
        bool litTruth = truth.data[p * truth.channels] >= threshold;
        bool litEstimate = estimate.data[p * estimate.channels] >= threshold;
        if (litTruth && !litEstimate) ++counts.litButDark;
        if (!litTruth && litEstimate) ++counts.darkButLit;
    }
    return counts;
}

Image rgb8ToImage(std::span<const std::uint8_t> rgba8, int width, int height) {
    Image img(width, height, 3);
    if (rgba8.size() < img.pixels() * 4) throw std::invalid_argument("rgb8ToImage: too few pixels");
    for (std::size_t p = 0; p < img.pixels(); ++p)
        for (int c = 0; c < 3; ++c) img.data[p * 3 + c] = rgba8[p * 4 + c] / 255.0f;
    return img;
}

Image boxFilter(const Image& src, int k) {
    if (k < 1 || src.width % k != 0 || src.height % k != 0)
        throw std::invalid_argument("boxFilter: the size is not a multiple of k");
    Image out(src.width / k, src.height / k, src.channels, 0.0f);
    const double norm = 1.0 / double(k * k);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (int c = 0; c < src.channels; ++c) {
                double sum = 0;
                for (int j = 0; j < k; ++j)
                    for (int i = 0; i < k; ++i)
                        sum += src.at(x * k + i, y * k + j, c);
                out.data[(std::size_t(y) * out.width + x) * out.channels + c] = float(sum * norm);
            }
    return out;
}

Image resizeBilinear(const Image& src, int width, int height) {
    Image out(width, height, src.channels);
    float sx = float(src.width) / width, sy = float(src.height) / height;
    for (int y = 0; y < height; ++y) {
        float fy = std::clamp((y + 0.5f) * sy - 0.5f, 0.0f, float(src.height - 1));
        int y0 = int(fy), y1 = std::min(y0 + 1, src.height - 1);
        float ty = fy - y0;
        for (int x = 0; x < width; ++x) {
            float fx = std::clamp((x + 0.5f) * sx - 0.5f, 0.0f, float(src.width - 1));
            int x0 = int(fx), x1 = std::min(x0 + 1, src.width - 1);
            float tx = fx - x0;
            for (int c = 0; c < src.channels; ++c) {
                float top = src.at(x0, y0, c) * (1 - tx) + src.at(x1, y0, c) * tx;
                float bottom = src.at(x0, y1, c) * (1 - tx) + src.at(x1, y1, c) * tx;
                out.at(x, y, c) = top * (1 - ty) + bottom * ty;
            }
        }
    }
    return out;
}

Image firstChannels(const Image& src, int channels) {
    Image out(src.width, src.height, channels);
    for (std::size_t p = 0; p < src.pixels(); ++p)
        for (int c = 0; c < channels; ++c)
            out.data[p * channels + c] = src.data[p * src.channels + c];
    return out;
}

Image luminance(const Image& src) {
    Image out(src.width, src.height, 1);
    for (std::size_t p = 0; p < src.pixels(); ++p) {
        const float* v = &src.data[p * src.channels];
        out.data[p] = src.channels >= 3 ? 0.2126f * v[0] + 0.7152f * v[1] + 0.0722f * v[2] : v[0];
    }
    return out;
}

}  // namespace bodhi::accuracy
