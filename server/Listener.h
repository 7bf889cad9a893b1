#pragma once
// Owns a listening socket: binds --host:port, accepts, asks ConnectionTracker for a place and
// hands each connection to an HttpConnection (a WebSocket upgrade on /api/v1/stream becomes a
// WsConnection there). Connection limits are enforced here, at accept, before a request is
// read; a connection over every limit goes to Refusal. On close the backlog is answered, not
// reset.
#include <memory>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>

#include "server/NetServices.h"

namespace bodhi::server {

/// --host as an address: an IP literal ("[::1]" too) or localhost, which binds 127.0.0.1.
/// Throws std::runtime_error naming the flag for anything else.
boost::asio::ip::address listenAddress(const std::string& host);

class Listener : public std::enable_shared_from_this<Listener> {
public:
    /// Binds and listens at once, so port() is valid before run(). Throws on failure.
    Listener(boost::asio::io_context& ioc, const std::string& host, int port, NetServices& s);
    void run();
    void close();
    int port() const { return mPort; }

private:
    void accept();
    void onAccept(boost::asio::ip::tcp::socket socket);
    boost::asio::io_context& mIoc;
    boost::asio::ip::tcp::acceptor mAcceptor;
    boost::asio::steady_timer mBackoff;
    NetServices& mServices;
    int mPort = 0;
};

}  // namespace bodhi::server
