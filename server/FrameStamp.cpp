#include "server/FrameStamp.h"

#include <algorithm>

namespace bodhi::server {

using protocol::PathMark;

void stampHeader(FrameHeaderBytes& header, const std::optional<InputPath>& path,
                 const SocketMarks& marks, std::uint32_t prevWriteUs) {
    auto put = [&](std::size_t offset, std::uint32_t v) {
        for (std::size_t i = 0; i < 4; ++i)
            header[offset + i] = static_cast<std::uint8_t>(v >> (8 * i));
    };
    auto us = [](std::chrono::steady_clock::duration d) {
        const auto v = std::chrono::duration_cast<std::chrono::microseconds>(d).count();
        return static_cast<std::uint32_t>(std::clamp<std::int64_t>(v, 0, protocol::kNoPath - 1));
    };
    if (path) {
        for (std::size_t i = 0; i < protocol::kHeaderPathMarks; ++i) {
            const auto m = static_cast<PathMark>(i);
            const auto at = m == PathMark::Queued       ? marks.queued
                            : m == PathMark::WriteStart ? marks.writeStart
                                                        : (*path)[m];
            put(protocol::kPathOffset + 4 * i, us(at - path->arrived));
        }
    }
    put(protocol::kPrevWriteOffset, prevWriteUs);
}

std::array<double, protocol::kPathMarks> pathSpans(const InputPath& path, const SocketMarks& marks,
                                                   std::chrono::steady_clock::time_point written) {
    std::array<double, protocol::kPathMarks> spans{};
    auto prev = path.arrived;
    for (std::size_t i = 0; i < protocol::kPathMarks; ++i) {
        const auto m = static_cast<PathMark>(i);
        const auto at = m == PathMark::Queued       ? marks.queued
                        : m == PathMark::WriteStart ? marks.writeStart
                        : m == PathMark::Written    ? written
                                                    : path[m];
        spans[i] = std::max(0.0, std::chrono::duration<double>(at - prev).count());
        prev = std::max(prev, at);
    }
    return spans;
}

}  // namespace bodhi::server
