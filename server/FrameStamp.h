#pragma once
// Owns the per-socket marks of a frame's way out: the encoded message is shared by every socket
// of its session, so each socket patches its own copy of the header with the input path up to
// its write (PathMark::Queued: the frame reached this socket's mailbox; WriteStart: its first
// byte went to the socket) and the previous frame's write time; once the last byte is in the
// kernel, the path's spans go to /metrics. Pure functions of the times given.
#include <array>
#include <chrono>
#include <cstdint>
#include <optional>

#include "protocol/Stream.h"
#include "server/RenderService.h"

namespace bodhi::server {

/// When one frame reached this socket's mailbox and when its write started.
struct SocketMarks {
    std::chrono::steady_clock::time_point queued, writeStart;
};

using FrameHeaderBytes = std::array<std::uint8_t, protocol::kFrameHeaderSize>;

/// Writes the input path (us after `path->arrived` for each PathMark up to WriteStart, clamped
/// below kNoPath; left as encoded when `path` is empty) and `prevWriteUs` into `header`.
void stampHeader(FrameHeaderBytes& header, const std::optional<InputPath>& path,
                 const SocketMarks& marks, std::uint32_t prevWriteUs);

/// Seconds from each mark to the next (the first from the kernel's receipt), `written` the last
/// byte's hand-over to the kernel; never negative, a mark earlier than one before it counts 0.
std::array<double, protocol::kPathMarks> pathSpans(const InputPath& path, const SocketMarks& marks,
                                                   std::chrono::steady_clock::time_point written);

}  // namespace bodhi::server
