// What the kernel says of a connected socket, on a local socket pair: the bytes the peer has
// not taken yet, and whether the peer closed.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <unistd.h>

#include <array>

#include "server/SocketHelpers.h"

using namespace bodhi::server;

namespace {

struct SocketPair {
    int fd[2] = {-1, -1};
    SocketPair() { EXPECT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, fd), 0); }
    ~SocketPair() {
        for (int f : fd)
            if (f >= 0) ::close(f);
    }
    void close(int i) {
        ::close(fd[i]);
        fd[i] = -1;
    }
};

}  // namespace

TEST(SocketHelpers, TheOutQueueHoldsWhatThePeerHasNotReadYet) {
    SocketPair p;
    EXPECT_EQ(kernelOutQueue(p.fd[0]), 0u);
    std::array<char, 1000> buf{};
    ASSERT_EQ(::write(p.fd[0], buf.data(), buf.size()), ssize_t(buf.size()));
    EXPECT_GE(kernelOutQueue(p.fd[0]), buf.size());
    ASSERT_EQ(::read(p.fd[1], buf.data(), buf.size()), ssize_t(buf.size()));
    EXPECT_EQ(kernelOutQueue(p.fd[0]), 0u);
    EXPECT_EQ(kernelOutQueue(-1), 0u);  // a failed query is 0, not garbage
}

TEST(SocketHelpers, APeerIsClosedOnlyOnceItsSideIsShutAndNothingIsLeftToRead) {
    SocketPair p;
    EXPECT_FALSE(peerClosed(p.fd[0]));  // open, silent
    ASSERT_EQ(::write(p.fd[1], "x", 1), 1);
    EXPECT_FALSE(peerClosed(p.fd[0]));  // a byte waits: the peek leaves it there
    EXPECT_FALSE(peerClosed(p.fd[0]));
    char c = 0;
    ASSERT_EQ(::read(p.fd[0], &c, 1), 1);
    EXPECT_EQ(c, 'x');
    ::shutdown(p.fd[1], SHUT_WR);
    EXPECT_TRUE(peerClosed(p.fd[0]));  // a half-close counts as gone
    p.close(1);
    EXPECT_TRUE(peerClosed(p.fd[0]));
}

TEST(SocketHelpers, ConfigSecondsBecomeTimerDurations) {
    EXPECT_EQ(secondsToDuration(0.25), std::chrono::milliseconds(250));
    EXPECT_EQ(secondsToDuration(0), std::chrono::steady_clock::duration::zero());
}
