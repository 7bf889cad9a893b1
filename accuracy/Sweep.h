#pragma once
// The speed-against-accuracy sweep: each knob moved alone from the scene's starting quality,
// every setting timed (median over repeats) and scored per term.
#include <string>
#include <vector>

#include "accuracy/Evaluation.h"

namespace bodhi::accuracy {

struct SweepRow {
    std::string scene;
    std::string knob;    ///< "default", "shadowMapSize", ..., "jpegQuality", "resolutionScale"
    double value = 0;
    protocol::Quality quality;
    int jpegQuality = 85;
    double resolutionScale = 1.0;
    double gpuMs = 0;   ///< summed pass times of the frame (display-view passes excluded)
    double costMs = 0;  ///< gpuMs, plus the JPEG encode wall time for jpegQuality rows
    TermErrors errors;
};

struct SweepOptions {
    int repeats = 3;
    bool progress = true;
};

/// The values each knob takes in the sweep (the defaults are among them).
std::vector<double> knobValues(const std::string& knob);
const std::vector<std::string>& knobNames();

std::vector<SweepRow> runSweep(const Evaluator& evaluator, const SweepOptions& options);

void writeCsv(const std::string& path, const std::vector<SweepRow>& rows);
void writeJson(const std::string& path, const std::vector<SweepRow>& rows);
/// Reads back what writeCsv wrote (for quality=auto without re-running the sweep).
std::vector<SweepRow> readCsv(const std::string& path);

}  // namespace bodhi::accuracy
