#pragma once
// The speed-against-accuracy sweep: each knob moved alone from the scene's starting quality,
// every setting timed (median over repeats) and scored per term.
#include <string>
#include <vector>

#include "accuracy/Evaluation.h"

namespace bodhi::accuracy {

struct SweepRow {
    std::string scene;
    std::string knob;  ///< "default", "shadow_map_size", ..., "jpeg_quality", "resolution_scale"
    double value = 0;
    core::Quality quality;
    int jpegQuality = 85;
    double resolutionScale = 1.0;
    double gpuMs = 0;   ///< summed pass times of the frame (display-view passes excluded)
    double cpuMs = 0;   ///< process CPU time of the render call (on llvmpipe: the "GPU" work)
    double costMs = 0;  ///< gpuMs or cpuMs (SweepOptions), plus JPEG encode time for JPEG rows
    TermErrors errors;
};

struct SweepOptions {
    int repeats = 3;
    /// Cost from process CPU time instead of timer queries: on llvmpipe the GPU is the CPU, and
    /// on a shared machine wall-clock timers also count other processes' load; CPU time does
    /// not (it includes readback and the CPU side of each frame, a near-constant offset).
    bool costFromCpu = false;
    /// GPU cost only: before its measured renders each setting renders unmeasured for at least
    /// this long (and at least `repeats` times). The scoring before it leaves the GPU idle for
    /// seconds and an idle data-centre GPU can drop to a fifth of its clock; a few unmeasured
    /// frames do not bring it back, half a second of back-to-back frames does (measurements:
    /// docs/accuracy.md).
    double costWarmupMs = 1000;
    bool progress = true;
    /// The knobs to move (knobNames() entries); empty: all of them.
    std::vector<std::string> knobs;
    /// A temporal row (temporal taa, or a render_scale row, which is one) is scored on the last
    /// of this many frames in one history, run up along a camera orbit of orbitDegPerS degrees
    /// a second at 30 frames a second that ends at the scene's view (0: at rest).
    int temporalFrames = 16;
    double orbitDegPerS = 0;
};

/// The values each knob takes in the sweep (the defaults are among them).
std::vector<double> knobValues(const std::string& knob);
const std::vector<std::string>& knobNames();
/// Sets knob `knob` (a knobNames() entry, or "default" for none) to v; enum knobs take their
/// index. The one place a knob name maps onto the settings.
void applyKnob(const std::string& knob, double v, core::Quality& q, int& jpeg, double& scale);
/// The value of `knob` in these settings (the inverse of applyKnob).
double knobValue(const std::string& knob, const core::Quality& q, int jpeg, double scale);

/// The frame scored for `desc` (the first render) and its cost: gpuMs is
/// Evaluator::servedGpuMs (the frame as a server sends it, JPEG included); cpuMs the process CPU
/// time of the scoring render, the fastest of `repeats` (the minimum is the least disturbed by
/// other load; llvmpipe's cost).
core::FrameImage timedRender(const Evaluator& evaluator, const core::FrameDesc& desc,
                                 const SweepOptions& options, double& gpuMs, double& cpuMs);

/// Encodes the frame's final stage as JPEG at `quality`, decodes it and scores the decoded image
/// as the final term of `errors`. Returns the encoder's wall time in ms (median of 5).
double scoreJpeg(const Evaluator& evaluator, const core::FrameImage& frame, int quality,
                 TermErrors& errors);

std::vector<SweepRow> runSweep(const Evaluator& evaluator, const SweepOptions& options);

void writeCsv(const std::string& path, const std::vector<SweepRow>& rows);
void writeJson(const std::string& path, const std::vector<SweepRow>& rows);
/// Reads back what writeCsv wrote (for quality=auto without re-running the sweep).
std::vector<SweepRow> readCsv(const std::string& path);

}  // namespace bodhi::accuracy
