#include "server/Listener.h"

#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core/error.hpp>

#include "server/HttpConnection.h"
#include "server/Refusal.h"
#include "server/StampedStream.h"

namespace bodhi::server {

namespace net = boost::asio;
using tcp = net::ip::tcp;
using error_code = boost::system::error_code;

net::ip::address listenAddress(const std::string& host) {
    if (host == "localhost") return net::ip::address_v4::loopback();
    std::string literal = host;
    if (literal.size() > 2 && literal.front() == '[' && literal.back() == ']')
        literal = literal.substr(1, literal.size() - 2);
    error_code ec;
    const auto a = net::ip::make_address(literal, ec);
    if (ec)
        throw std::runtime_error("--host '" + host +
                                 "' is neither an IP address nor localhost: " + ec.message());
    return a;
}

Listener::Listener(net::io_context& ioc, const std::string& host, int port, NetServices& s)
    : mIoc(ioc), mAcceptor(net::make_strand(ioc)), mBackoff(ioc), mServices(s) {
    const tcp::endpoint ep(listenAddress(host), static_cast<unsigned short>(port));
    mAcceptor.open(ep.protocol());
    mAcceptor.set_option(net::socket_base::reuse_address(true));
    mAcceptor.bind(ep);
    mAcceptor.listen(net::socket_base::max_listen_connections);
    enableReceiveTimestamps(mAcceptor.native_handle());  // where each input's path starts
    mPort = mAcceptor.local_endpoint().port();
}

void Listener::run() {
    accept();
}

void Listener::close() {
    net::post(mAcceptor.get_executor(), [self = shared_from_this()] {
        error_code ec;
        // Connections already in the backlog would be reset by the close: answer them first
        // (health with its state, anything else 503 shutting_down).
        self->mAcceptor.non_blocking(true, ec);
        for (int i = 0; i < 4096 && !ec; ++i) {
            tcp::socket socket(self->mIoc);
            self->mAcceptor.accept(socket, ec);
            if (!ec)
                refuse(socket, false,
                       ApiError(503, "shutting_down", "the server is shutting down", {}, 5));
        }
        self->mAcceptor.close(ec);
        self->mBackoff.cancel();
    });
}

void Listener::accept() {
    mAcceptor.async_accept(net::make_strand(mIoc),
                           [self = shared_from_this()](error_code ec, tcp::socket socket) {
                               if (!self->mAcceptor.is_open()) return;
                               if (ec) {
                                   // E.g. out of file descriptors: back off instead of spinning on
                                   // the error.
                                   if (ec == net::error::operation_aborted) return;
                                   self->mBackoff.expires_after(std::chrono::milliseconds(50));
                                   self->mBackoff.async_wait([self](error_code e) {
                                       if (!e) self->accept();
                                   });
                                   return;
                               }
                               self->onAccept(std::move(socket));
                               self->accept();
                           });
}

void Listener::onAccept(tcp::socket socket) {
    NetServices& s = mServices;
    error_code addrEc;
    const auto remote = socket.remote_endpoint(addrEc);
    const std::string address = addrEc ? std::string("?") : remote.address().to_string();
    const auto admission = s.connections.admit(address);
    if (admission == ConnectionTracker::Admission::Refused) {
        // What has already sent its request is decided now; only a silent connection
        // waits, so a flood that sends at once does not fill the waits.
        if (!answerOverLimit(socket, s, address, false)) {
            if (s.connections.beginRefusalWait())
                std::make_shared<RefusalWait>(std::move(socket), s, address)->start();
            else
                answerOverLimit(socket, s, address, true);
        }
        return;
    }
    auto slot = std::make_shared<ConnectionSlot>(s.connections, address, admission, s.metrics);
    // Frames are latency-critical: without this, Nagle holds a frame's last segment until
    // the client ACKs the previous one, which delayed ACK turns into one client input
    // period (or 40 ms) of added input-to-frame latency.
    error_code nd;
    socket.set_option(tcp::no_delay(true), nd);
    std::make_shared<HttpConnection>(std::move(socket), s, std::move(slot))->run();
}

}  // namespace bodhi::server
