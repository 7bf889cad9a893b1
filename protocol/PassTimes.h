#pragma once
// The X-Bodhi-Gpu-Ms header: "name=ms,..." per pass in execution order, 3 decimals. The
// examples in PROTOCOL.md and openapi.yaml are checked against it on a real frame
// (tests/renderer/DocExamplesTest.cpp).
#include <cstdio>
#include <string>

#include "core/FrameImage.h"

namespace bodhi::protocol {

inline std::string passTimesHeader(const core::FrameImage& f) {
    std::string s;
    for (const auto& p : f.passes) {
        char ms[32];
        std::snprintf(ms, sizeof ms, "%.3f", p.gpuMs);
        s += (s.empty() ? "" : ",") + p.name + "=" + ms;
    }
    return s;
}

}  // namespace bodhi::protocol
