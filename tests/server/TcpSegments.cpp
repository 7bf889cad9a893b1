#include "tests/server/TcpSegments.h"

#include <linux/tcp.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cstddef>

namespace bodhi::test {

std::optional<TcpReceived> tcpReceived(int fd) {
    tcp_info info{};
    socklen_t len = sizeof info;
    if (::getsockopt(fd, IPPROTO_TCP, TCP_INFO, &info, &len) != 0) return std::nullopt;
    if (len < offsetof(tcp_info, tcpi_data_segs_in) + sizeof info.tcpi_data_segs_in)
        return std::nullopt;
    return TcpReceived{info.tcpi_bytes_received, info.tcpi_data_segs_in};
}

}  // namespace bodhi::test
