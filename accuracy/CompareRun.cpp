// `bodhi compare`: the final image's three scores for any pair of display images.
#include <cstdio>
#include <exception>

#include "accuracy/Commands.h"
#include "accuracy/ImageFiles.h"
#include "accuracy/JsonOut.h"

namespace bodhi::accuracy {

int runCompare(const CompareRun& run) {
    try {
        const Image truth = readDisplayImage(run.truth);
        const Image test = readDisplayImage(run.test, run.jpegQuality);
        if (truth.width != test.width || truth.height != test.height) {
            std::fprintf(stderr,
                         "bodhi compare: the images differ in size: %s is %dx%d, %s %dx%d\n",
                         run.truth.c_str(), truth.width, truth.height, run.test.c_str(), test.width,
                         test.height);
            return 1;
        }
        const double p = psnr(truth, test), s = ssim(truth, test);
        const Image map = flipMap(truth, test, run.pixelsPerDegree);
        const double f = mean(map);
        if (!run.flipMap.empty()) writePng(run.flipMap, map);
        if (run.json) {
            nlohmann::json j{{"width", truth.width},
                             {"height", truth.height},
                             {"psnr", finiteOrNull(p)},
                             {"ssim", s},
                             {"flip", f},
                             {"pixels_per_degree", run.pixelsPerDegree},
                             {"jpeg_quality", run.jpegQuality > 0 ? nlohmann::json(run.jpegQuality)
                                                                  : nlohmann::json(nullptr)}};
            std::printf("%s\n", j.dump().c_str());
        } else {
            std::printf("%dx%d: PSNR %.2f dB, SSIM %.4f, FLIP %.4f (at %.1f pixels per degree)\n",
                        truth.width, truth.height, p, s, f, run.pixelsPerDegree);
        }
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bodhi compare: %s\n", e.what());
        return 1;
    }
}

}  // namespace bodhi::accuracy
