#pragma once
// quality=auto: the cheapest knob settings whose measured error meets a target, from a sweep.
//
// The rule. The sweep moves one knob at a time from the starting quality, so each row says what
// one knob alone costs and what it does to every term. Each knob mostly drives one term (shadow
// map size, taps and bleeding the shadow; samples, radius and blur the AO; JPEG quality and
// resolution the final image), so the knobs are chosen independently: for each knob, among its
// swept values whose row meets every target, take the one with the lowest cost, but only if it
// is cheaper than the knob's starting value by more than the timer noise; otherwise the knob
// keeps its start (a saving inside the noise is no saving, and the start is the better image).
// The noise is read off the sweep itself: every knob's sweep renders the starting setting
// again; the median of those costs is the start's cost every saving is taken against, and 3 x
// their robust spread (1.4826 x the median absolute deviation) the margin. With fewer than 3
// such rows the margin is 0 and a knob's saving is against its own row at the start value (or
// the default row). A knob whose start misses the target takes its cheapest passing value
// whatever it costs; one with no passing value keeps its starting value, and the choice is
// flagged unmet. ssaoRadius is never changed: it defines the AO's look (its truth moves with
// it).
// Because the chosen knobs combine, the caller should render the combination once and
// check it (bodhi quality does and reports both).
#include <functional>
#include <string>
#include <vector>

#include "accuracy/Sweep.h"

namespace bodhi::accuracy {

/// Upper bounds on each term's error; a negative bound is not checked. The defaults are issue
/// 13's bounds, the target the shipped accuracy/auto_default.json was chosen for (its SSIM bound
/// per size is set by tools/gpu_auto_table.sh); PSNR is unchecked (against the path-traced truth
/// no setting reaches a fixed dB bound, and SSIM bounds the final already).
struct ErrorTarget {
    double shadowMae = 0.05;
    double shadowDarkButLit = 0.005;  ///< light-bleeding fraction of surface pixels
    double aoMae = 0.05;
    double diffuseRelMae = 0.01;
    double finalMinPsnr = -1;    ///< dB; a lower bound (negative = unchecked)
    double finalMinSsim = 0.90;  ///< a lower bound (negative = unchecked)
};

bool meets(const TermErrors& e, const ErrorTarget& t);

/// The start's cost and the margin of the rule above, from the rows of `scene` whose settings
/// are all the "default" row's: their median, and 3 x 1.4826 x their median absolute deviation.
/// Both 0 (unknown) with fewer than 3 such rows.
struct StartCost {
    double medianMs = 0;
    double noiseMs = 0;
    int rows = 0;  ///< how many rows timed the start setting
};
StartCost startCost(const std::vector<SweepRow>& rows, const std::string& scene = {});

struct AutoChoice {
    core::Quality quality;
    int jpegQuality = 85;
    double resolutionScale = 1.0;
    bool metAll = true;              ///< every knob found a passing value
    double predictedCostMs = 0;      ///< the start's cost (startCost) minus each knob's saving
    double costNoiseMs = 0;          ///< the margin a saving had to beat (the rule above)
    std::vector<std::string> notes;  ///< per knob: what was chosen and why
};

/// Applies the rule above to one scene's rows (those of `scene`; all rows if it is empty).
AutoChoice autoQuality(const ErrorTarget& target, const std::vector<SweepRow>& rows,
                       const std::string& scene = {});

/// autoQuality, then checked: `measure` renders a choice and scores it. While the combination
/// misses the target, the changed knob whose own sweep row is worst on the first failing term
/// goes back to its starting value (errors of knobs that share a term, above all the final
/// image's, add up; one-at-a-time rows cannot see that). Ends when the target is met or no knob
/// is left changed; `measured` gets the last measurement.
AutoChoice autoQualityChecked(const ErrorTarget& target, const std::vector<SweepRow>& rows,
                              const std::string& scene,
                              const std::function<SweepRow(const AutoChoice&)>& measure,
                              SweepRow& measured);

}  // namespace bodhi::accuracy
