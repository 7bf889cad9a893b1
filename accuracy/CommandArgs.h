#pragma once
// Argument parsing shared by `bodhi reference` and `bodhi quality` (internal to accuracy/).
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "protocol/FrameDesc.h"

namespace bodhi::accuracy::cli {

struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

inline double number(const std::string& flag, const std::string& v, double lo, double hi) {
    char* end = nullptr;
    double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !(x >= lo && x <= hi))
        throw UsageError(flag + " takes a number in [" + std::to_string(lo) + ", " +
                         std::to_string(hi) + "]");
    return x;
}

inline std::vector<std::string> split(const std::string& v, char sep = ',') {
    std::vector<std::string> out;
    std::size_t pos = 0;
    for (;;) {
        std::size_t c = v.find(sep, pos);
        out.push_back(v.substr(pos, c == std::string::npos ? std::string::npos : c - pos));
        if (c == std::string::npos) return out;
        pos = c + 1;
    }
}

inline protocol::Vec3 vec3(const std::string& flag, const std::string& v) {
    auto parts = split(v);
    if (parts.size() != 3) throw UsageError(flag + " takes x,y,z");
    return {float(number(flag, parts[0], -1e6, 1e6)), float(number(flag, parts[1], -1e6, 1e6)),
            float(number(flag, parts[2], -1e6, 1e6))};
}

inline void size(const std::string& v, protocol::FrameDesc& d) {
    auto x = v.find('x');
    if (x == std::string::npos) throw UsageError("--size takes WxH, e.g. 320x180");
    d.width = int(number("--size", v.substr(0, x), 16, protocol::kMaxImageSide));
    d.height = int(number("--size", v.substr(x + 1), 16, protocol::kMaxImageSide));
}

template <std::size_t N>
int named(const std::string& flag, const std::string& v,
          const std::array<std::string_view, N>& names) {
    int i = protocol::enumIndex(names, v);
    if (i < 0) {
        std::string list;
        for (auto n : names) list += (list.empty() ? "" : ", ") + std::string(n);
        throw UsageError(flag + " takes one of " + list);
    }
    return i;
}

/// Parses one quality flag into `q`; false if `flag` is not one.
inline bool qualityFlag(const std::string& flag, const std::string& v, protocol::Quality& q) {
    if (flag == "--shadow-map-size")
        q.shadowMapSize = int(number(flag, v, 64, 8192));
    else if (flag == "--poisson-taps")
        q.poissonTaps = int(number(flag, v, 1, 32));
    else if (flag == "--bleed")
        q.bleedReduction = float(number(flag, v, 0, 0.99));
    else if (flag == "--ssao-samples")
        q.ssaoSamples = int(number(flag, v, 1, 64));
    else if (flag == "--ssao-radius")
        q.ssaoRadius = float(number(flag, v, 1e-4, 10));
    else if (flag == "--ssao-blur-taps")
        q.ssaoBlurTaps = int(number(flag, v, 0, 64));
    else if (flag == "--ssao-method")
        q.ssaoMethod = protocol::SsaoMethod(named(flag, v, protocol::kSsaoMethodNames));
    else
        return false;
    return true;
}

}  // namespace bodhi::accuracy::cli
