#include "core/Knobs.h"

#include <cstdio>

namespace bodhi::core {
namespace {

std::string list(std::span<const std::string_view> names, std::string_view sep) {
    std::string s;
    for (auto n : names) s += (s.empty() ? "" : std::string(sep)) + std::string(n);
    return s;
}

}  // namespace

std::string numberText(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, v == double(long(v)) ? "%.0f" : "%g", v);
    return buf;
}

std::string floatText(double v) {
    return numberText(double(float(v)));
}

std::string describe(const Range& r) {
    return std::string(r.loOpen ? "(" : "[") + numberText(r.lo) + ", " + numberText(r.hi) +
           (r.hiOpen ? ")" : "]");
}

const QualityKnob* findKnob(std::string_view wire) {
    for (const auto& k : kQualityKnobs)
        if (k.wire == wire) return &k;
    return nullptr;
}

const QualityKnob* findKnobByFlag(std::string_view flag) {
    for (const auto& k : kQualityKnobs)
        if (k.flag == flag) return &k;
    return nullptr;
}

std::string describeValues(const QualityKnob& k) {
    switch (k.kind()) {
        case QualityKnob::Kind::Bool:
            return "true, false";
        case QualityKnob::Kind::Enum:
            return list(k.names, ", ");
        default:
            return describe(k.range);
    }
}

std::string describeDefault(const QualityKnob& k) {
    return knobText(k, Quality{});
}

std::string knobText(const QualityKnob& k, const Quality& q) {
    const double v = k.get(q);
    switch (k.kind()) {
        case QualityKnob::Kind::Bool:
            return v != 0 ? "true" : "false";
        case QualityKnob::Kind::Enum:
            return std::string(k.name(int(v)));
        default:
            return floatText(v);
    }
}

}  // namespace bodhi::core
