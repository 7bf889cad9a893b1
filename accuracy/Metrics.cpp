#include "accuracy/Metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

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
