#pragma once
// quality=auto: the cheapest knob settings whose measured error meets a target, from a sweep.
//
// The rule. The sweep moves one knob at a time from the starting quality, so each row says what
// one knob alone costs and what it does to every term. Each knob mostly drives one term (shadow
// map size, taps and bleeding the shadow; samples, radius and blur the AO; JPEG quality and
// resolution the final image), so the knobs are chosen independently: for each knob, among its
// swept values whose row meets every target, take the one with the lowest cost (ties: higher
// quality). A knob with no passing value keeps its starting value, and the choice is flagged
// unmet. ssaoRadius is never changed: it defines the AO's look (its truth moves with it).
// Because the chosen knobs combine, the caller should render the combination once and
// check it (bodhi quality does and reports both).
#include <functional>
#include <string>
#include <vector>

#include "accuracy/Sweep.h"

namespace bodhi::accuracy {

/// Upper bounds on each term's error; a negative bound is not checked.
struct ErrorTarget {
    double shadowMae = 0.05;
    double shadowDarkButLit = 0.01;  ///< light-bleeding fraction of surface pixels
    double aoMae = 0.08;
    double diffuseRelMae = 0.05;
    double finalMinPsnr = 30.0;  ///< dB; a lower bound (negative = unchecked)
    double finalMinSsim =
        0.90;  ///< a lower bound (negative = unchecked); JPEG q85 at 320x180 is ~0.93
};

bool meets(const TermErrors& e, const ErrorTarget& t);

struct AutoChoice {
    protocol::Quality quality;
    int jpegQuality = 85;
    double resolutionScale = 1.0;
    bool metAll = true;              ///< every knob found a passing value
    double predictedCostMs = 0;      ///< the default row's cost minus each knob's saving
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
