#include "server/Refusal.h"

#include <array>

#include <boost/beast/core/error.hpp>

#include "server/HttpConnection.h"

namespace bodhi::server {

namespace net = boost::asio;
using tcp = net::ip::tcp;
using error_code = boost::system::error_code;

bool asksForMonitoring(std::string_view first) {
    return first.starts_with("GET /api/v1/health ") || first.starts_with("GET /api/v1/health?") ||
           first.starts_with("GET /metrics ") || first.starts_with("GET /metrics?");
}

std::string refusalResponse(std::string_view first, bool healthy, const ApiError& refusal) {
    // A health check's request is usually in the socket by the time it is accepted (it waited
    // in the backlog): that one is still answered, with the server's state.
    if (first.starts_with("GET /api/v1/health ")) {
        const std::string body = healthy ? R"({"status":"ok"})" : R"({"status":"draining"})";
        return std::string(healthy ? "HTTP/1.1 200 OK" : "HTTP/1.1 503 Service Unavailable") +
               "\r\nServer: bodhi\r\nContent-Type: application/json\r\nConnection: close\r\n"
               "Content-Length: " +
               std::to_string(body.size()) + "\r\n\r\n" + body;
    }
    const std::string body = errorJson(refusal);
    return "HTTP/1.1 503 Service Unavailable\r\nServer: bodhi\r\n"
           "Content-Type: application/json\r\nRetry-After: " +
           std::to_string(refusal.retryAfterS) +
           "\r\nConnection: close\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" +
           body;
}

void refuse(tcp::socket& socket, bool healthy, const ApiError& refusal) {
    error_code ec;
    socket.non_blocking(true, ec);
    std::array<char, 64> peek{};
    const std::size_t n = socket.read_some(net::buffer(peek), ec);
    const std::string res = refusalResponse(std::string_view(peek.data(), n), healthy, refusal);
    socket.write_some(net::buffer(res), ec);  // a fresh socket's send buffer is empty
    socket.shutdown(tcp::socket::shutdown_both, ec);
    socket.close(ec);
}

bool answerOverLimit(tcp::socket& socket, NetServices& s, const std::string& address, bool final) {
    error_code ec;
    std::array<char, 32> peek{};
    socket.non_blocking(true, ec);
    const std::size_t n = socket.receive(net::buffer(peek), tcp::socket::message_peek, ec);
    if (n == 0 && !final && (ec == net::error::would_block || ec == net::error::try_again))
        return false;
    if (asksForMonitoring(std::string_view(peek.data(), n)) &&
        s.connections.admitMonitor() == ConnectionTracker::Admission::Monitor) {
        socket.non_blocking(false, ec);
        auto slot = std::make_shared<ConnectionSlot>(
            s.connections, address, ConnectionTracker::Admission::Monitor, s.metrics);
        std::make_shared<HttpConnection>(std::move(socket), s, std::move(slot))->run();
        return true;
    }
    ++s.metrics.connectionsRefused;
    refuse(socket, s.service.running() && !s.service.draining(),
           ApiError(503, "too_many_connections", "connection limit reached", {}, 1));
    return true;
}

RefusalWait::RefusalWait(tcp::socket&& socket, NetServices& s, std::string address)
    : mSocket(std::move(socket)),
      mTimer(mSocket.get_executor()),
      mS(s),
      mAddress(std::move(address)) {}

RefusalWait::~RefusalWait() {
    mS.connections.endRefusalWait();
}

void RefusalWait::start() {
    mTimer.expires_after(std::chrono::milliseconds(kRefusalWaitMs));
    mTimer.async_wait([self = shared_from_this()](error_code ec) {
        if (!ec) self->decide();
    });
    mSocket.async_wait(tcp::socket::wait_read,
                       [self = shared_from_this()](error_code) { self->decide(); });
}

void RefusalWait::decide() {
    if (mDecided) return;
    mDecided = true;
    mTimer.cancel();
    answerOverLimit(mSocket, mS, mAddress, true);
}

}  // namespace bodhi::server
