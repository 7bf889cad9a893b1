#pragma once
// Helpers every connection type shares: what the kernel holds for a connected socket (bytes not
// yet acknowledged, whether the peer closed) and the conversion of the config's timeouts
// (seconds as doubles) to timer durations. No Beast here, only the descriptor.
#include <chrono>
#include <cstddef>

namespace bodhi::server {

/// `s` seconds as a steady-clock duration (the config gives timeouts as doubles).
std::chrono::steady_clock::duration secondsToDuration(double s);

/// Bytes the kernel holds for this socket, sent but not acknowledged or not sent yet (0 when
/// the query fails).
std::size_t kernelOutQueue(int fd);

/// Whether the peer closed (or reset) its side, by a non-blocking peek that consumes nothing.
/// As nginx does, a client that sent its request and then shut down its sending half counts as
/// gone (HTTP/1.1 clients do not half-close). Only meaningful while nothing else reads the
/// socket.
bool peerClosed(int fd);

}  // namespace bodhi::server
