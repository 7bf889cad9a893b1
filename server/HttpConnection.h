#pragma once
// Owns one accepted HTTP/1.1 connection: reads requests under the header, idle and probation
// deadlines and the size limits, hands each to the REST router (Api) and writes its answer,
// one access-log line per answer. A WebSocket upgrade on /api/v1/stream is checked here (host,
// origin, token, session owner) and the socket handed to a WsConnection.
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/string_body.hpp>

#include "server/Http.h"
#include "server/NetServices.h"

namespace bodhi::server {

class HttpConnection : public std::enable_shared_from_this<HttpConnection> {
public:
    HttpConnection(boost::asio::ip::tcp::socket&& socket, NetServices& s,
                   std::shared_ptr<ConnectionSlot> slot);
    void run();

private:
    using HttpRequest = boost::beast::http::request<boost::beast::http::string_body>;

    bool onProbation() const;
    void read();
    void onHeader(boost::beast::error_code ec, std::size_t);
    void onRead(boost::beast::error_code ec, std::size_t);
    /// A read error as the answer it gets; false when the connection just ends.
    bool failRead(boost::beast::error_code ec);
    void fail(const ApiError& e);
    void serve(HttpRequest req, std::string path, const std::string& query);
    void upgrade(HttpRequest req, std::string path, const std::string& query);
    /// What an accepted upgrade streams: the session it joins (?session=) or created for
    /// `sink`, and the subprotocol to answer with.
    struct Upgrade {
        std::string session;
        bool created = false;
        std::string subprotocol;
    };
    /// Checks an upgrade request (path, host, origin, token, draining, session owner); throws
    /// ApiError.
    Upgrade acceptUpgrade(const Request& r, FrameSink* sink);
    void drain();
    void drainMore();
    void writeResponse(Response r, bool keepAlive, unsigned version, bool head);
    void shutdown();
    void accessLog(int status, std::size_t bytes, boost::beast::error_code ec);

    boost::beast::tcp_stream mStream;
    boost::beast::flat_buffer mBuffer;
    std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> mParser;
    NetServices& mS;
    std::shared_ptr<ConnectionSlot> mSlot;
    std::vector<char> mDrainBuf;
    std::size_t mDrained = 0;
    std::uint64_t mRequests = 0;
    bool mInFlight = false;
    std::chrono::steady_clock::time_point mStarted;
    std::string mMethod, mPath, mRoute;
};

}  // namespace bodhi::server
