#include "accuracy/AutoQuality.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>

#include "core/Knobs.h"

namespace bodhi::accuracy {
namespace {
double knobValue(const std::string& knob, const SweepRow& r) {
    return accuracy::knobValue(knob, r.quality, r.jpegQuality, r.resolutionScale);
}

// Why quality=auto never changes `knob`, or null when it may.
const char* keptBecause(const std::string& knob) {
    // The radius defines what the AO looks like (its truth changes with it): not traded for speed.
    if (knob == "ssao_radius") return "it sets the look, not the accuracy";
    const core::QualityKnob* k = core::findKnob(knob);
    if (k && k->needsHistory) return "scored with a history a REST frame does not have";
    return nullptr;
}

double knobValueOfChoice(const std::string& knob, const AutoChoice& c) {
    return accuracy::knobValue(knob, c.quality, c.jpegQuality, c.resolutionScale);
}

void setKnob(const std::string& knob, double v, AutoChoice& c) {
    applyKnob(knob, v, c.quality, c.jpegQuality, c.resolutionScale);
}

bool sameValue(double a, double b) {
    return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b));
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
}  // namespace

StartCost startCost(const std::vector<SweepRow>& rows, const std::string& scene) {
    const SweepRow* base = nullptr;
    for (const auto& r : rows)
        if ((scene.empty() || r.scene == scene) && r.knob == "default") base = &r;
    StartCost out;
    if (!base) return out;
    std::vector<double> costs;
    for (const auto& r : rows) {
        if (!scene.empty() && r.scene != scene) continue;
        bool same = true;
        for (const auto& knob : knobNames())
            same = same && sameValue(knobValue(knob, r), knobValue(knob, *base));
        if (same) costs.push_back(r.costMs);
    }
    out.rows = int(costs.size());
    if (costs.size() < 3) return out;
    out.medianMs = median(costs);
    for (double& c : costs) c = std::abs(c - out.medianMs);
    out.noiseMs = 3 * 1.4826 * median(costs);
    return out;
}

bool meets(const TermErrors& e, const ErrorTarget& t) {
    auto under = [](double v, double bound) {
        return bound < 0 || !std::isfinite(v) || v <= bound;
    };
    auto over = [](double v, double bound) { return bound < 0 || v >= bound; };
    return under(e.shadowMae, t.shadowMae) && under(e.shadowDarkButLit, t.shadowDarkButLit) &&
           under(e.aoMae, t.aoMae) && under(e.diffuseRelMae, t.diffuseRelMae) &&
           over(e.finalPsnr, t.finalMinPsnr) && over(e.finalSsim, t.finalMinSsim);
}

AutoChoice autoQuality(const ErrorTarget& target, const std::vector<SweepRow>& all,
                       const std::string& scene) {
    std::vector<const SweepRow*> rows;
    const SweepRow* base = nullptr;
    for (const auto& r : all) {
        if (!scene.empty() && r.scene != scene) continue;
        rows.push_back(&r);
        if (r.knob == "default") base = &r;
    }
    if (!base) throw std::invalid_argument("autoQuality: no 'default' row for the scene");
    AutoChoice c;
    c.quality = base->quality;
    c.jpegQuality = base->jpegQuality;
    c.resolutionScale = base->resolutionScale;
    const StartCost sc = startCost(all, scene);
    c.predictedCostMs = sc.rows >= 3 ? sc.medianMs : base->costMs;
    c.costNoiseMs = sc.noiseMs;
    std::vector<std::string> knobs;
    for (const SweepRow* r : rows)
        if (r->knob != "default" && std::find(knobs.begin(), knobs.end(), r->knob) == knobs.end())
            knobs.push_back(r->knob);
    for (const auto& knob : knobs) {
        if (const char* why = keptBecause(knob)) {
            c.notes.push_back(knob + ": kept (" + why + ")");
            continue;
        }
        // The knob's own row at its starting value (the same setting as the start, timed
        // again). Savings are taken against the median of all such rows when there are enough
        // of them (one row may be an outlier), else against this one.
        const SweepRow* start = nullptr;
        for (const SweepRow* r : rows)
            if (r->knob == knob && sameValue(r->value, knobValue(knob, *base))) start = r;
        const double startCost = sc.rows >= 3 ? sc.medianMs : start ? start->costMs : base->costMs;
        const bool startPasses = meets(start ? start->errors : base->errors, target);
        const SweepRow* best = nullptr;
        bool anyPasses = false;
        for (const SweepRow* r : rows) {
            if (r->knob != knob || !meets(r->errors, target)) continue;
            anyPasses = true;
            // While the start passes, a value must save more than the noise to replace it.
            if (startPasses && r->costMs >= startCost - c.costNoiseMs) continue;
            // The cost ranks first; among equal costs the value with the better error is kept,
            // which for these knobs is the higher setting.
            if (!best || r->costMs < best->costMs - 1e-9 ||
                (std::abs(r->costMs - best->costMs) <= 1e-9 && r->value > best->value))
                best = r;
        }
        char note[256];
        if (!anyPasses) {
            c.metAll = false;
            std::snprintf(note, sizeof note, "%s: no swept value meets the target; kept the start",
                          knob.c_str());
            c.notes.push_back(note);
            continue;
        }
        if (!best) {
            std::snprintf(note, sizeof note,
                          "%s: kept %g (%.3f ms; no passing value saves more than the %.3f ms "
                          "noise)",
                          knob.c_str(), knobValue(knob, *base), startCost, c.costNoiseMs);
            c.notes.push_back(note);
            continue;
        }
        double v = best->value;
        setKnob(knob, v, c);
        c.predictedCostMs -= std::max(0.0, startCost - best->costMs);
        std::snprintf(note, sizeof note, "%s = %g (%.3f ms against %.3f ms at the start value)",
                      knob.c_str(), v, best->costMs, startCost);
        c.notes.push_back(note);
    }
    // Savings are summed as if independent; resolution scale overlaps every other saving, so
    // the prediction is only a guide and is kept above the cheapest measured row.
    double cheapest = c.predictedCostMs;
    for (const SweepRow* r : rows) cheapest = std::min(cheapest, r->costMs);
    c.predictedCostMs = std::max(c.predictedCostMs, cheapest);
    return c;
}

namespace {
// Each term as "larger is worse", with its bound in the same units (nullopt = unchecked).
using Bound = std::optional<double>;
struct Term {
    const char* name;
    double (*worse)(const TermErrors&);
    Bound (*bound)(const ErrorTarget&);
};
Bound upper(double b) {
    return b < 0 ? Bound{} : Bound{b};
}
Bound lower(double b) {
    return b < 0 ? Bound{} : Bound{-b};
}
double finiteOr0(double v) {
    return std::isfinite(v) ? v : 0.0;
}
const Term kTerms[] = {
    {"shadow_mae", [](const TermErrors& e) { return e.shadowMae; },
     [](const ErrorTarget& t) { return upper(t.shadowMae); }},
    {"shadow_dark_but_lit", [](const TermErrors& e) { return e.shadowDarkButLit; },
     [](const ErrorTarget& t) { return upper(t.shadowDarkButLit); }},
    {"ao_mae", [](const TermErrors& e) { return e.aoMae; },
     [](const ErrorTarget& t) { return upper(t.aoMae); }},
    {"diffuse_rel_mae", [](const TermErrors& e) { return finiteOr0(e.diffuseRelMae); },
     [](const ErrorTarget& t) { return upper(t.diffuseRelMae); }},
    {"final_psnr", [](const TermErrors& e) { return -e.finalPsnr; },
     [](const ErrorTarget& t) { return lower(t.finalMinPsnr); }},
    {"final_ssim", [](const TermErrors& e) { return -e.finalSsim; },
     [](const ErrorTarget& t) { return lower(t.finalMinSsim); }},
};
}  // namespace

AutoChoice autoQualityChecked(const ErrorTarget& target, const std::vector<SweepRow>& rows,
                              const std::string& scene,
                              const std::function<SweepRow(const AutoChoice&)>& measure,
                              SweepRow& measured) {
    AutoChoice c = autoQuality(target, rows, scene);
    const SweepRow* base = nullptr;
    for (const auto& r : rows)
        if ((scene.empty() || r.scene == scene) && r.knob == "default") base = &r;
    for (;;) {
        measured = measure(c);
        if (meets(measured.errors, target)) return c;
        const Term* failing = nullptr;
        for (const Term& term : kTerms)
            if (Bound b = term.bound(target); b && term.worse(measured.errors) > *b) {
                failing = &term;
                break;
            }
        // The changed knobs and their rows; pick the one worst on the failing term.
        const SweepRow* worst = nullptr;
        for (const auto& r : rows) {
            if ((!scene.empty() && r.scene != scene) || r.knob == "default") continue;
            bool chosen = std::abs(r.value - knobValueOfChoice(r.knob, c)) <=
                          1e-6 * std::max(1.0, std::abs(r.value));
            bool changed = std::abs(knobValueOfChoice(r.knob, c) - knobValue(r.knob, *base)) >
                           1e-6 * std::max(1.0, std::abs(r.value));
            if (!chosen || !changed) continue;
            if (!worst || (failing && failing->worse(r.errors) > failing->worse(worst->errors)))
                worst = &r;
        }
        if (!worst) {
            c.metAll = false;
            c.notes.push_back("checked: the target is missed even with every knob at its start");
            return c;
        }
        setKnob(worst->knob, knobValue(worst->knob, *base), c);
        c.notes.push_back("checked: " + worst->knob + " back to its start (" +
                          (failing ? failing->name : "target") + " missed in combination)");
    }
}

}  // namespace bodhi::accuracy
