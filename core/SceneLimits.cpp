#include "core/SceneLimits.h"

#include <charconv>

namespace bodhi::core {

bool setSceneLimit(SceneLimits& limits, const SceneLimitField& field, std::string_view value) {
    std::uint64_t v = 0;
    auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
    if (ec != std::errc() || p != value.data() + value.size() || v < 1 || v > (1ull << 62))
        return false;
    limits.*field.member = v;
    return true;
}

std::string sceneLimitsHelp() {
    const SceneLimits defaults;
    std::string out;
    for (const auto& f : kSceneLimitFields) {
        std::string line = "  " + std::string(f.flag) + " N";
        line.resize(std::max<std::size_t>(line.size() + 1, 26), ' ');
        out += line + std::string(f.help) + " (" + std::to_string(defaults.*f.member) + ")\n";
    }
    return out;
}

}  // namespace bodhi::core
