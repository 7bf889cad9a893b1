#pragma once
// Image error metrics for the accuracy work: MAE, RMSE, PSNR, SSIM, LDR-FLIP and shadow
// misclassification.
// Plain float images, no GL, so the metrics are tested against an independent implementation
// (scikit-image, see tools/accuracy_expected.py) on fixed image pairs.
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

namespace bodhi::accuracy {

/// Interleaved float image, rows top to bottom.
struct Image {
    int width = 0;
    int height = 0;
    int channels = 1;
    std::vector<float> data;

    Image() = default;
    Image(int w, int h, int c, float fill = 0.0f)
        : width(w), height(h), channels(c), data(std::size_t(w) * h * c, fill) {}
    float& at(int x, int y, int c = 0) { return data[(std::size_t(y) * width + x) * channels + c]; }
    float at(int x, int y, int c = 0) const {
        return data[(std::size_t(y) * width + x) * channels + c];
    }
    std::size_t pixels() const { return std::size_t(width) * height; }
};

/// Per-pixel mask: non-zero = the pixel counts. An empty mask counts every pixel.
using Mask = std::vector<std::uint8_t>;

/// Mean absolute error over every channel of the counted pixels.
double mae(const Image& a, const Image& b, const Mask& mask = {});
/// The mean of every value of every channel (0 for an empty image).
double mean(const Image& img);
/// Root mean square error over every channel of the counted pixels.
double rmse(const Image& a, const Image& b, const Mask& mask = {});
/// 10 log10(peak^2 / MSE) over every channel (as skimage's peak_signal_noise_ratio with
/// data_range = peak). Identical images give +infinity.
double psnr(const Image& a, const Image& b, double peak = 1.0);

/// SSIM after Wang et al. 2004: 11x11 Gaussian window, sigma 1.5, K1 = 0.01, K2 = 0.03,
/// population (not sample) covariances. Computed per channel and averaged over channels; the
/// mean is taken over the pixels whose window lies inside the image (skimage crops the same
/// 5-pixel border), so border handling does not enter. Images must be at least 11x11.
double ssim(const Image& a, const Image& b, double dataRange = 1.0);

/// The viewer FLIP assumes by default (the paper's): 0.7 m from a 0.7 m wide 3840-pixel display,
/// about 67 pixels per degree of visual angle.
inline constexpr double kFlipPixelsPerDegree = 0.7 * (3840.0 / 0.7) * std::numbers::pi / 180.0;

/// LDR-FLIP after Andersson et al. 2020 ("FLIP: A Difference Evaluator for Alternating Images"),
/// per pixel: 0 = indistinguishable, 1 = the most different. Both images hold sRGB-encoded values
/// in [0, 1] (RGB or RGBA, alpha ignored; one channel is read as grey). The colour pipeline filters
/// the opponent channels with the paper's contrast sensitivity functions at `pixelsPerDegree`,
/// so detail too fine for the viewer to resolve does not count; edges and points the images do
/// not share raise the error. Not symmetric: `reference` is the truth. pixelsPerDegree in
/// [1, 1000], else std::invalid_argument (the filters grow with it).
Image flipMap(const Image& reference, const Image& test,
              double pixelsPerDegree = kFlipPixelsPerDegree);
/// The mean of flipMap (lower is better): mean(flipMap(...)).
double flip(const Image& reference, const Image& test,
            double pixelsPerDegree = kFlipPixelsPerDegree);

struct ShadowCounts {
    std::size_t counted = 0;
    std::size_t litButDark = 0;  ///< truth >= threshold, estimate < threshold (over-darkening)
    std::size_t darkButLit = 0;  ///< truth < threshold, estimate >= threshold (light bleeding)
    double litButDarkFraction() const { return counted ? double(litButDark) / counted : 0.0; }
    double darkButLitFraction() const { return counted ? double(darkButLit) / counted : 0.0; }
};
/// Classifies channel 0 of both images as lit/dark at `threshold` and counts disagreements.
ShadowCounts shadowMisclassification(const Image& truth, const Image& estimate,
                                     float threshold = 0.5f, const Mask& mask = {});

/// Bilinear resample (pixel centres aligned), used to compare a scaled render with full size.
Image resizeBilinear(const Image& src, int width, int height);
/// RGBA8 pixels (an 8-bit display image, alpha dropped) as RGB in [0, 1].
Image rgb8ToImage(std::span<const std::uint8_t> rgba8, int width, int height);
/// Each k x k block of `src` averaged into one pixel (what supersampling does to a frame); the
/// size must be a multiple of k.
Image boxFilter(const Image& src, int k);
/// Keeps the first `channels` channels.
Image firstChannels(const Image& src, int channels);
/// Display luminance (Rec. 709 weights) of an RGB(A) image: a one-channel image.
Image luminance(const Image& src);

}  // namespace bodhi::accuracy
