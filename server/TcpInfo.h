#pragma once
// What the kernel's TCP stack knows of a socket's link (TCP_INFO), in its own file: the kernel's
// struct tcp_info (linux/tcp.h) clashes with the C library's older one that Boost includes.
#include <cstdint>
#include <optional>

namespace bodhi::server {

/// The path as the kernel's TCP stack measured it, from one TCP_INFO read: the smoothed round
/// trip and the smallest seen (the path without any queue), the bytes the socket holds that it
/// has not yet sent (the congestion window is full), and the latest delivery-rate sample in
/// bytes a second (what the path carried over the last round trip; nullopt when the application
/// having nothing to send limited it, which says nothing of the link's capacity). nullopt when
/// the kernel does not say the round trip.
struct TcpPath {
    double srttMs = 0.0;
    double minRttMs = 0.0;
    std::uint64_t notSentBytes = 0;
    std::optional<double> deliveryRate;
};
std::optional<TcpPath> tcpPath(int fd);

/// What the kernel counted on the socket's receiving side; nullopt when it does not say.
struct TcpReceived {
    std::uint64_t bytes = 0;         ///< tcpi_bytes_received
    std::uint32_t dataSegments = 0;  ///< tcpi_data_segs_in
};
std::optional<TcpReceived> tcpReceived(int fd);

}  // namespace bodhi::server
