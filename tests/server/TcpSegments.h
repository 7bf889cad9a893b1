#pragma once
// What the kernel counted on a TCP socket's receiving side (TCP_INFO): kept apart from the tests
// because <linux/tcp.h> clashes with the <netinet/tcp.h> that httplib includes.
#include <cstdint>
#include <optional>

namespace bodhi::test {

struct TcpReceived {
    std::uint64_t bytes = 0;         ///< tcpi_bytes_received
    std::uint32_t dataSegments = 0;  ///< tcpi_data_segs_in
};
/// nullopt when the kernel does not say.
std::optional<TcpReceived> tcpReceived(int fd);

}  // namespace bodhi::test
