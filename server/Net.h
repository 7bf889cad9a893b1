#pragma once
// Boost.Beast owns the listening sockets. Each connection reads HTTP requests; a WebSocket upgrade
// on /api/v1/stream becomes a WsConnection, every other request goes to the REST router (Api).
#include <memory>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>

#include "server/Api.h"
#include "server/Metrics.h"
#include "server/RenderService.h"
#include "server/ServerConfig.h"

namespace bodhi::server {

struct NetServices {
    const ServerConfig& config;
    Api& api;
    RenderService& service;
    Metrics& metrics;
};

class Listener : public std::enable_shared_from_this<Listener> {
public:
    /// Binds and listens at once, so port() is valid before run(). Throws on failure.
    Listener(boost::asio::io_context& ioc, const std::string& host, int port, NetServices& s);
    void run();
    void close();
    int port() const { return mPort; }

private:
    void accept();
    boost::asio::io_context& mIoc;
    boost::asio::ip::tcp::acceptor mAcceptor;
    boost::asio::steady_timer mBackoff;
    NetServices& mServices;
    int mPort = 0;
};

}  // namespace bodhi::server
