#include "server/TcpInfo.h"

#include <linux/tcp.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cstddef>

namespace bodhi::server {

std::optional<double> tcpDeliveryRate(int fd) {
    tcp_info info{};
    socklen_t len = sizeof info;
    if (::getsockopt(fd, IPPROTO_TCP, TCP_INFO, &info, &len) != 0) return std::nullopt;
    // Older kernels return a shorter struct: the field is absent there.
    if (len < offsetof(tcp_info, tcpi_delivery_rate) + sizeof info.tcpi_delivery_rate)
        return std::nullopt;
    if (info.tcpi_delivery_rate_app_limited || info.tcpi_delivery_rate == 0) return std::nullopt;
    return double(info.tcpi_delivery_rate);
}

}  // namespace bodhi::server
