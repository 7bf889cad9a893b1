#pragma once
// What `bodhi reference`, `bodhi quality` and `bodhi compare` run once app/ has parsed their
// flags (app/ReferenceCommand.cpp, app/QualityCommand.cpp, app/CompareCommand.cpp).
#include <string>
#include <vector>

#include "accuracy/AutoQuality.h"
#include "accuracy/Evaluation.h"
#include "accuracy/PathTracer.h"
#include "accuracy/Reference.h"
#include "accuracy/Sweep.h"

namespace bodhi::accuracy {

struct ReferenceRun {
    SceneCase scene;     ///< name "default" or "scene" (a --scene file); desc holds the quality
    std::string stress;  ///< a generated stress scene instead (stressSceneNames())
    std::string output;  ///< file prefix; empty: print only
    ReferenceOptions reference;
    PathOptions path;
    /// Samples per pixel at which the direct truth is also scored while it accumulates to
    /// path.samplesPerPixel (ascending; larger ones are dropped): convergence of the truth.
    std::vector<int> convergence;
    /// Not 0: the scored frame is the last of this many temporal frames (quality.temporal taa,
    /// one history) along a camera orbit about the view's target at orbitDegPerS and 30 frames
    /// a second, ending at the scored view.
    int temporalFrames = 0;
    double orbitDegPerS = 45.0;
};
/// Traces the Embree reference of one frame, prints each term's error at the given quality and
/// writes the truth images. Returns the exit status (1 on a failure).
int runReference(ReferenceRun run);

struct QualityRun {
    core::FrameDesc base;  ///< size and starting quality of every scene
    /// Frame sizes to sweep, each with its own reference; empty: base's size alone. Each size's
    /// quality=auto choice is an entry of auto_<scene>.json carrying that width and height.
    std::vector<std::pair<int, int>> sizes;
    std::vector<std::string> scenes = {"default", "stacked", "thin", "grazing"};
    std::string outDir = "quality-out";
    SweepOptions sweep;
    ReferenceOptions reference;
    ErrorTarget target;
    /// Not empty: no sweep; each size's rows are read from this folder of an earlier run at the
    /// same sizes (DIR/quality.csv for one size, DIR/WxH/quality.csv for several) and only the
    /// quality=auto choices are made and measured (a new target or rule, no re-measuring).
    std::string fromSweep;
    bool plot = true;
};
/// The knob sweep on the default and stress scenes, CSV/JSON, the chart and the quality=auto
/// choice. Returns the exit status.
int runQuality(const QualityRun& run);

struct CompareRun {
    std::string truth;    ///< the reference image (PNG or JPEG), e.g. `bodhi reference`'s truth
    std::string test;     ///< the image scored against it, of the same size
    std::string flipMap;  ///< where to write the per-pixel FLIP map as PNG; empty: none
    double pixelsPerDegree = kFlipPixelsPerDegree;
    bool json = false;  ///< one JSON object on stdout instead of a line of text
    int jpegQuality = 0;  ///< > 0: `test` is scored as it decodes after JPEG at this quality
};
/// PSNR, SSIM and FLIP of one image against another (the scores `bodhi reference` gives the
/// final image). Returns the exit status: 0, or 1 with the reason on stderr.
int runCompare(const CompareRun& run);

}  // namespace bodhi::accuracy
