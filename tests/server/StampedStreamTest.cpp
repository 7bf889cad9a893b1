// StampedStream: the kernel's receive time of what a WebSocket read returns, so an input's path
// starts when it reached the server and not when a busy or sleeping I/O thread read it.
#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>

#include <array>
#include <chrono>
#include <thread>

#include "server/StampedStream.h"

using namespace std::chrono_literals;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using bodhi::server::StampedStream;

TEST(StampedStream, AReadKnowsWhenTheKernelReceivedItsBytesNotWhenItRan) {
    net::io_context io;
    tcp::acceptor acceptor(io, tcp::endpoint(net::ip::address_v4::loopback(), 0));
    bodhi::server::enableReceiveTimestamps(acceptor.native_handle());
    tcp::socket client(io);
    client.connect(acceptor.local_endpoint());
    StampedStream server(boost::beast::tcp_stream(acceptor.accept()));
    EXPECT_FALSE(server.lastArrival()) << "nothing read yet";

    std::array<char, 16> buf{};
    std::size_t got = 0;
    boost::beast::error_code ec;
    auto readOnce = [&] {
        io.restart();
        server.async_read_some(net::buffer(buf),
                               [&](boost::beast::error_code e, std::size_t n) { ec = e, got = n; });
        io.run();
    };
    // The kernel starts stamping a moment after the first socket asks: the first bytes may
    // come unstamped.
    std::optional<std::chrono::steady_clock::time_point> arrived;
    std::chrono::steady_clock::time_point sent, readAt;
    for (int i = 0; i < 20 && !arrived; ++i) {
        sent = std::chrono::steady_clock::now();
        net::write(client, net::buffer(std::string("hello")));
        std::this_thread::sleep_for(80ms);  // the bytes wait in the kernel: a slow reader
        readOnce();
        readAt = std::chrono::steady_clock::now();
        ASSERT_FALSE(ec) << ec.message();
        ASSERT_EQ(got, 5u);
        EXPECT_EQ(std::string(buf.data(), got), "hello");
        arrived = server.lastArrival();
    }
    if (!arrived) GTEST_SKIP() << "this kernel gives no receive timestamps on TCP";
    EXPECT_GE(readAt - *arrived, 70ms) << "the stamp is the kernel's, before the wait";
    EXPECT_LT(*arrived - sent, 30ms) << "and close to the send";

    // A read that has to wait for its bytes completes when they come, stamped then.
    std::thread writer([&] {
        std::this_thread::sleep_for(30ms);
        net::write(client, net::buffer(std::string("ab")));
    });
    readOnce();
    writer.join();
    ASSERT_FALSE(ec) << ec.message();
    EXPECT_EQ(got, 2u);
    ASSERT_TRUE(server.lastArrival());
    EXPECT_GE(*server.lastArrival() - *arrived, 25ms);

    // The peer's close is the end of the stream.
    client.close();
    readOnce();
    EXPECT_EQ(ec, net::error::eof);
}
