#pragma once
// Owns a WebSocket connection's TCP stream beneath Beast's websocket layer and reads it with
// recvmsg under SO_TIMESTAMPNS, so that each read knows when the kernel received the bytes it
// returned. An input's way through the server starts there: the time its IO thread took to wake
// up and read it is the server's too, and a read handler's clock would leave it out. Writes,
// teardown and the lowest layer (beast::tcp_stream) are the wrapped stream's.
#include <cerrno>
#include <chrono>
#include <cstddef>
#include <optional>
#include <utility>

#include <sys/uio.h>

#include <boost/asio/associated_executor.hpp>
#include <boost/asio/async_result.hpp>
#include <boost/asio/bind_executor.hpp>
#include <boost/asio/buffer.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/websocket/teardown.hpp>

namespace bodhi::server {

namespace stamped_detail {

inline constexpr std::size_t kMaxIov = 16;

/// One non-blocking recvmsg into `iov`: the bytes read, 0 at the end of the stream, or -errno.
/// `arrived`: the kernel's receive time of the newest segment read, where the kernel gave one.
long recvStamped(int fd, iovec* iov, std::size_t iovCount,
                 std::optional<std::chrono::steady_clock::time_point>& arrived);
}  // namespace stamped_detail

/// Turns on the kernel's receive timestamps for `fd` (best effort: false where refused). The
/// kernel starts stamping packets a moment after the first socket asks, so a listener asks at
/// start-up and its connections (which inherit it) have stamps from their first input.
bool enableReceiveTimestamps(int fd);

class StampedStream {
public:
    using Clock = std::chrono::steady_clock;
    using next_layer_type = boost::beast::tcp_stream;
    using executor_type = next_layer_type::executor_type;

    explicit StampedStream(next_layer_type&& next) : mNext(std::move(next)) {
        enableReceiveTimestamps(mNext.socket().native_handle());
    }

    executor_type get_executor() noexcept { return mNext.get_executor(); }
    next_layer_type& next_layer() noexcept { return mNext; }
    const next_layer_type& next_layer() const noexcept { return mNext; }

    /// When the kernel received the bytes of the last read that returned any (nullopt before
    /// one, or where the kernel gives no timestamps).
    std::optional<Clock::time_point> lastArrival() const { return mLastArrival; }

    template <class MutableBuffers, class ReadHandler>
    auto async_read_some(const MutableBuffers& buffers, ReadHandler&& handler) {
        return boost::asio::async_initiate<ReadHandler,
                                           void(boost::beast::error_code, std::size_t)>(
            [this](auto h, const MutableBuffers& b) { startRead(b, std::move(h)); }, handler,
            buffers);
    }

    template <class ConstBuffers, class WriteHandler>
    auto async_write_some(const ConstBuffers& buffers, WriteHandler&& handler) {
        return mNext.async_write_some(buffers, std::forward<WriteHandler>(handler));
    }

private:
    /// One try at the bytes, then a wait for the socket to be readable and another. `inHandler`:
    /// called from the wait's completion, already on the handler's executor, so the handler runs
    /// at once; from the initiation it must be posted.
    template <class MutableBuffers, class Handler>
    void startRead(const MutableBuffers& buffers, Handler handler, bool inHandler = false) {
        auto ex = boost::asio::get_associated_executor(handler, get_executor());
        iovec iov[stamped_detail::kMaxIov];
        std::size_t n = 0, total = 0;
        for (auto it = boost::asio::buffer_sequence_begin(buffers);
             it != boost::asio::buffer_sequence_end(buffers) && n < stamped_detail::kMaxIov; ++it) {
            const boost::asio::mutable_buffer b(*it);
            if (b.size() == 0) continue;
            iov[n++] = {b.data(), b.size()};
            total += b.size();
        }
        boost::beast::error_code ec;
        std::size_t bytes = 0;
        if (total > 0 && !mNext.socket().is_open()) {
            ec = boost::asio::error::bad_descriptor;
        } else if (total > 0) {
            std::optional<Clock::time_point> arrived;
            const long got =
                stamped_detail::recvStamped(mNext.socket().native_handle(), iov, n, arrived);
            if (got == -EAGAIN || got == -EWOULDBLOCK) {
                mNext.socket().async_wait(
                    boost::asio::socket_base::wait_read,
                    boost::asio::bind_executor(ex, [this, buffers, h = std::move(handler)](
                                                       boost::beast::error_code e) mutable {
                        if (e) return h(e, 0);
                        startRead(buffers, std::move(h), true);
                    }));
                return;
            }
            if (got > 0) {
                bytes = static_cast<std::size_t>(got);
                if (arrived) mLastArrival = arrived;
            } else if (got == 0) {
                ec = boost::asio::error::eof;
            } else {
                ec = boost::beast::error_code(static_cast<int>(-got),
                                              boost::system::system_category());
            }
        }
        if (inHandler) return handler(ec, bytes);
        boost::asio::post(ex, [h = std::move(handler), ec, bytes]() mutable { h(ec, bytes); });
    }

    next_layer_type mNext;
    std::optional<Clock::time_point> mLastArrival;
};

// Beast's websocket closes its next layer through these (found by argument-dependent lookup).
void teardown(boost::beast::role_type role, StampedStream& s, boost::beast::error_code& ec);

template <class TeardownHandler>
void async_teardown(boost::beast::role_type role, StampedStream& s, TeardownHandler&& handler) {
    using boost::beast::websocket::async_teardown;
    async_teardown(role, s.next_layer().socket(), std::forward<TeardownHandler>(handler));
}

}  // namespace bodhi::server
