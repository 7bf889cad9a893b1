#include "server/StampedStream.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>

#include <sys/socket.h>

namespace bodhi::server {

bool enableReceiveTimestamps(int fd) {
    const int on = 1;
    return fd >= 0 && ::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) == 0;
}

namespace stamped_detail {

long recvStamped(int fd, iovec* iov, std::size_t iovCount,
                 std::optional<std::chrono::steady_clock::time_point>& arrived) {
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr msg{};
    msg.msg_iov = iov;
    msg.msg_iovlen = iovCount;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const long got = ::recvmsg(fd, &msg, MSG_DONTWAIT);
    arrived.reset();
    if (got < 0) return -errno;
    if (got == 0) return 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_TIMESTAMPNS) continue;
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        // The kernel's stamp is on the wall clock: carried over to the steady clock by how long
        // ago it was. Never later than now.
        timespec nowWall{};
        ::clock_gettime(CLOCK_REALTIME, &nowWall);
        const auto steadyNow = std::chrono::steady_clock::now();
        const auto ago = std::chrono::seconds(nowWall.tv_sec - ts.tv_sec) +
                         std::chrono::nanoseconds(nowWall.tv_nsec - ts.tv_nsec);
        arrived = steadyNow - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::max(ago, decltype(ago)::zero()));
    }
    return got;
}

}  // namespace stamped_detail

void teardown(boost::beast::role_type role, StampedStream& s, boost::beast::error_code& ec) {
    boost::beast::websocket::teardown(role, s.next_layer().socket(), ec);
}

}  // namespace bodhi::server
