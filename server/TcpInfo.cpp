#include "server/TcpInfo.h"

#include <linux/tcp.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cstddef>
#include <utility>

namespace bodhi::server {

namespace {
// The socket's tcp_info and how many bytes of it the kernel filled (older kernels return a
// shorter struct: later fields are absent there).
std::optional<std::pair<tcp_info, socklen_t>> tcpInfo(int fd) {
    tcp_info info{};
    socklen_t len = sizeof info;
    if (::getsockopt(fd, IPPROTO_TCP, TCP_INFO, &info, &len) != 0) return std::nullopt;
    return std::pair{info, len};
}
#define BODHI_TCP_HAS(len, field) ((len) >= offsetof(tcp_info, field) + sizeof(tcp_info::field))
}  // namespace

std::optional<TcpPath> tcpPath(int fd) {
    const auto got = tcpInfo(fd);
    if (!got || !BODHI_TCP_HAS(got->second, tcpi_min_rtt) ||
        !BODHI_TCP_HAS(got->second, tcpi_notsent_bytes))
        return std::nullopt;
    const tcp_info& info = got->first;
    if (info.tcpi_rtt == 0 || info.tcpi_min_rtt == 0 || info.tcpi_min_rtt == ~0u)
        return std::nullopt;  // no round trip measured yet
    TcpPath path{info.tcpi_rtt / 1000.0, info.tcpi_min_rtt / 1000.0, info.tcpi_notsent_bytes, {}};
    if (BODHI_TCP_HAS(got->second, tcpi_delivery_rate) && !info.tcpi_delivery_rate_app_limited &&
        info.tcpi_delivery_rate != 0)
        path.deliveryRate = double(info.tcpi_delivery_rate);
    return path;
}

std::optional<TcpReceived> tcpReceived(int fd) {
    const auto got = tcpInfo(fd);
    if (!got || !BODHI_TCP_HAS(got->second, tcpi_data_segs_in)) return std::nullopt;
    return TcpReceived{got->first.tcpi_bytes_received, got->first.tcpi_data_segs_in};
}

#undef BODHI_TCP_HAS

}  // namespace bodhi::server
