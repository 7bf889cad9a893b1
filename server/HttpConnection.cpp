#include "server/HttpConnection.h"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

#include "protocol/Json.h"
#include "server/Log.h"
#include "server/SocketHelpers.h"
#include "server/WsConnection.h"

namespace bodhi::server {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

namespace {

constexpr std::uint32_t kHeaderLimit = 16 * 1024;
/// A connection over a limit gets this long to send its one request.
constexpr auto kProbationTimeout = std::chrono::seconds(1);

/// The transport-neutral request the REST router and Access see.
Request toRequest(const http::request<http::string_body>& req, std::string path,
                  const std::string& query) {
    Request r;
    r.method = std::string(req.method_string());
    r.path = std::move(path);
    r.query = parseQuery(query);
    for (const auto& f : req) {
        std::string name(f.name_string());
        for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        r.headers.emplace_back(std::move(name), std::string(f.value()));
    }
    return r;
}

}  // namespace

HttpConnection::HttpConnection(tcp::socket&& socket, NetServices& s,
                               std::shared_ptr<ConnectionSlot> slot)
    : mStream(std::move(socket)), mS(s), mSlot(std::move(slot)) {}

void HttpConnection::run() {
    net::dispatch(mStream.get_executor(),
                  beast::bind_front_handler(&HttpConnection::read, shared_from_this()));
}

/// Over a limit (probation or the monitoring reserve): one request, health or metrics only.
bool HttpConnection::onProbation() const {
    return mSlot->admission == ConnectionTracker::Admission::Probation ||
           mSlot->admission == ConnectionTracker::Admission::Monitor;
}

void HttpConnection::read() {
    mParser.emplace();
    mParser->body_limit(mS.config.maxBodyBytes);
    mParser->header_limit(kHeaderLimit);
    // Headers must come quickly on a new connection (slow-header clients hold a slot for at
    // most this), a kept-alive one may idle longer; over a limit, one second.
    if (onProbation())
        mStream.expires_after(kProbationTimeout);
    else
        mStream.expires_after(
            secondsToDuration(mRequests == 0 ? mS.config.headerTimeoutS : mS.config.idleTimeoutS));
    http::async_read_header(
        mStream, mBuffer, *mParser,
        beast::bind_front_handler(&HttpConnection::onHeader, shared_from_this()));
}

void HttpConnection::onHeader(beast::error_code ec, std::size_t) {
    if (ec) return onRead(ec, 0);
    if (!onProbation()) mStream.expires_after(secondsToDuration(mS.config.idleTimeoutS));
    http::async_read(mStream, mBuffer, *mParser,
                     beast::bind_front_handler(&HttpConnection::onRead, shared_from_this()));
}

void HttpConnection::fail(const ApiError& e) {
    mStarted = std::chrono::steady_clock::now();
    mMethod = "-";
    mPath = "-";
    mRoute = "malformed";
    ++mS.metrics.httpRequests;
    ++mS.metrics.httpErrors;
    writeResponse(errorResponse(e), false, 11, false);
}

bool HttpConnection::failRead(beast::error_code ec) {
    if (ec == http::error::end_of_stream) return false;
    if (ec == http::error::header_limit) {
        fail(ApiError(
            431, "header_too_large",
            "request headers over the limit of " + std::to_string(kHeaderLimit) + " bytes"));
        return true;
    }
    if (ec == http::error::body_limit) {
        fail(ApiError(
            413, "too_large",
            "request over the size limit of " + std::to_string(mS.config.maxBodyBytes) + " bytes"));
        return true;
    }
    if (ec == beast::error::timeout || ec == net::error::operation_aborted ||
        ec == net::error::connection_reset || ec == net::error::eof)
        return false;
    // Anything else is a malformed request: say so once, then drop the connection.
    fail(ApiError(400, "bad_request", "malformed HTTP: " + ec.message()));
    return true;
}

void HttpConnection::onRead(beast::error_code ec, std::size_t) {
    if (ec) {
        if (!failRead(ec)) shutdown();
        return;
    }
    ++mRequests;
    HttpRequest req = mParser->release();
    const std::string_view target(req.target().data(), req.target().size());
    const auto qpos = target.find('?');
    std::string path = percentDecode(target.substr(0, qpos));
    // For the access log and the duration histogram: the query is not logged (it can carry
    // a session id to join), nor any header (Authorization, the WebSocket token).
    mStarted = std::chrono::steady_clock::now();
    mMethod = std::string(req.method_string().substr(0, 16));
    mPath = path.substr(0, 256);
    mRoute = std::string(routeLabel(path));
    const std::string query =
        qpos == std::string_view::npos ? std::string() : std::string(target.substr(qpos + 1));

    if (onProbation() &&
        !(req.method() == http::verb::get && (path == "/api/v1/health" || path == "/metrics"))) {
        // Over a connection limit only health and metrics are answered (ConnectionTracker).
        ++mS.metrics.connectionsRefused;
        return fail(ApiError(503, "too_many_connections",
                             "connection limit reached (--max-connections, "
                             "--max-connections-per-client)",
                             {}, 1));
    }
    if (websocket::is_upgrade(req)) return upgrade(std::move(req), std::move(path), query);
    serve(std::move(req), std::move(path), query);
}

void HttpConnection::serve(HttpRequest req, std::string path, const std::string& query) {
    Request r = toRequest(req, std::move(path), query);
    r.body = std::move(req.body());
    // Whether the client closed while its request waits for an answer: nothing else reads the
    // socket meanwhile (the next request is read only after this one's answer).
    r.clientGone = [weak = weak_from_this()] {
        auto self = weak.lock();
        return !self || peerClosed(self->mStream.socket().native_handle());
    };
    const bool keepAlive = req.keep_alive() && !onProbation();
    const unsigned version = req.version();
    const bool head = req.method() == http::verb::head;
    auto self = shared_from_this();
    ++mS.metrics.httpInFlight;
    mInFlight = true;
    mS.api.handle(std::move(r), [self, keepAlive, version, head](Response res) {
        // Answers may come from the encoder pool: hop back onto this connection's strand.
        net::post(self->mStream.get_executor(),
                  [self, res = std::move(res), keepAlive, version, head]() mutable {
                      self->writeResponse(std::move(res), keepAlive, version, head);
                  });
    });
}

HttpConnection::Upgrade HttpConnection::acceptUpgrade(const Request& r, FrameSink* sink) {
    if (r.path != "/api/v1/stream")
        throw ApiError(404, "not_found", "WebSocket is served at /api/v1/stream");
    const Access& access = mS.api.access();
    access.checkHost(r);
    // Browsers send Origin on every WebSocket: the check that stops a page on another
    // site from opening a stream with the user's cookies, address or network position.
    access.checkOrigin(r);
    const std::string owner = access.authenticate(r, true);
    Upgrade u;
    u.subprotocol = Access::subprotocol(r);
    if (mS.service.draining())
        throw ApiError(503, "shutting_down", "the server is shutting down", {}, 5);
    if (auto it = r.query.find("session"); it != r.query.end()) {
        u.session = it->second;
        // Another owner's session is indistinguishable from a missing one.
        auto s = mS.service.session(u.session);
        if (!s || s->ownerId != owner)
            throw ApiError(404, "unknown_session", "no session '" + u.session.substr(0, 64) + "'",
                           "session");
    } else {
        u.session = mS.service.createSession(nullptr, {}, sink, owner).id;
        u.created = true;
    }
    return u;
}

void HttpConnection::upgrade(HttpRequest req, std::string path, const std::string& query) {
    ++mS.metrics.httpRequests;
    auto conn = std::make_shared<WsConnection>(mS);
    const Request r = toRequest(req, std::move(path), query);
    Upgrade u;
    try {
        u = acceptUpgrade(r, conn.get());
    } catch (...) {
        ++mS.metrics.httpErrors;
        Response res = errorResponse(toApiError(std::current_exception()));
        for (const auto& h : mS.api.access().corsHeaders(r)) res.headers.push_back(h);
        return writeResponse(std::move(res), false, req.version(), false);
    }
    mStream.expires_never();
    conn->start(std::move(mStream), std::move(req), std::move(u.session), u.created,
                std::move(u.subprotocol), mSlot);
}

// After an error that ends the connection the client may still be sending (a body over the
// limit): read and discard for a while before closing, or the kernel answers the unread
// bytes with a reset that can destroy our error response before the client reads it.
void HttpConnection::drain() {
    beast::error_code ec;
    mStream.socket().shutdown(tcp::socket::shutdown_send, ec);
    mStream.expires_after(std::chrono::seconds(2));
    mDrainBuf.resize(16 * 1024);
    drainMore();
}

void HttpConnection::drainMore() {
    mStream.async_read_some(net::buffer(mDrainBuf),
                            [self = shared_from_this()](beast::error_code e, std::size_t n) {
                                self->mDrained += n;
                                if (!e && self->mDrained < (8u << 20)) self->drainMore();
                            });
}

void HttpConnection::writeResponse(Response r, bool keepAlive, unsigned version, bool head) {
    const int status = r.status;
    auto res = std::make_shared<http::response<http::string_body>>(
        static_cast<http::status>(r.status), version);
    res->set(http::field::server, "bodhi");
    if (!r.contentType.empty()) res->set(http::field::content_type, r.contentType);
    for (const auto& [k, v] : r.headers) res->insert(k, v);
    // A draining server closes kept-alive connections after their answer.
    if (mS.service.draining()) keepAlive = false;
    res->keep_alive(keepAlive);
    const std::size_t n = r.body.size();
    res->body() = std::move(r.body);
    res->prepare_payload();
    if (head) {
        res->body().clear();
        res->content_length(n);
    }
    mStream.expires_after(secondsToDuration(mS.config.idleTimeoutS));
    http::async_write(mStream, *res,
                      [self = shared_from_this(), res, keepAlive, status](beast::error_code ec,
                                                                          std::size_t written) {
                          self->accessLog(status, written, ec);
                          if (self->mInFlight) {
                              self->mInFlight = false;
                              --self->mS.metrics.httpInFlight;
                          }
                          if (ec) return self->shutdown();
                          if (!keepAlive) return self->drain();
                          self->read();
                      });
}

void HttpConnection::shutdown() {
    beast::error_code ec;
    mStream.socket().shutdown(tcp::socket::shutdown_send, ec);
}

/// One line and one histogram sample per HTTP answer written (or failed to write).
void HttpConnection::accessLog(int status, std::size_t bytes, beast::error_code ec) {
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - mStarted).count();
    mS.metrics.addHttp(mRoute, mMethod, status, s);
    if (!log::enabled(log::Level::Info)) return;
    nlohmann::json f = {{"remote", mSlot->address}, {"method", mMethod}, {"path", mPath},
                        {"status", status},         {"bytes", bytes},    {"seconds", s}};
    if (ec) f["write_error"] = ec.message();
    log::info("http", f);
}

}  // namespace bodhi::server
