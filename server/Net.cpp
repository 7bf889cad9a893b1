#include "server/Net.h"

#include <atomic>
#include <deque>
#include <iostream>
#include <optional>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "protocol/Json.h"
#include "protocol/Stream.h"

namespace bodhi::server {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

namespace {

constexpr auto kHttpTimeout = std::chrono::seconds(30);
constexpr std::size_t kMaxQueuedTexts = 64;
constexpr std::uint32_t kHeaderLimit = 16 * 1024;

std::string errorText(const ApiError& e, const std::optional<std::uint64_t>& seq) {
    nlohmann::json j = nlohmann::json::parse(errorJson(e));
    j["type"] = "error";
    if (seq) j["seq"] = *seq;
    return j.dump();
}

// --- WebSocket ------------------------------------------------------------------------------

class WsConnection : public FrameSink, public std::enable_shared_from_this<WsConnection> {
public:
    explicit WsConnection(NetServices& s) : mS(s) {}
    // Must not call into RenderService: the last reference may drop under its lock.
    ~WsConnection() override = default;

    void start(beast::tcp_stream&& stream, http::request<http::string_body> req,
               std::string sessionId, bool created) {
        mWs.emplace(std::move(stream));
        mSessionId = std::move(sessionId);
        mCreated = created;
        beast::get_lowest_layer(*mWs).expires_never();  // the websocket keeps its own timeouts
        mWs->set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
        mWs->read_message_max(mS.config.maxBodyBytes);
        mWs->set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
            res.set(http::field::server, "bodhi");
        }));
        ++mS.metrics.wsConnections;
        mWs->async_accept(req, beast::bind_front_handler(&WsConnection::onAccept,
                                                         shared_from_this()));
    }

    // FrameSink: called from render/encoder threads; everything hops onto the strand.
    bool wantsFrame() const override { return !mMailboxFull.load(); }

    void deliver(std::shared_ptr<const EncodedFrame> frame) override {
        mMailboxFull = true;
        net::post(mWs->get_executor(), [self = shared_from_this(), frame = std::move(frame)] {
            self->onDeliver(std::move(frame));
        });
    }

    void sendText(std::string text) override {
        net::post(mWs->get_executor(), [self = shared_from_this(), t = std::move(text)]() mutable {
            self->queueText(std::move(t));
        });
    }

    void sessionEnded() override {
        net::post(mWs->get_executor(), [self = shared_from_this()] {
            self->mSessionGone = true;
            self->queueText(R"({"type":"session_ended"})");
            self->mCloseRequested = true;
            self->pump();
        });
    }

private:
    void onAccept(beast::error_code ec) {
        if (ec) return finish();
        try {
            mS.service.attach(mSessionId, weak_from_this());
        } catch (...) {
            // Deleted between the upgrade check and now.
            queueText(errorText(toApiError(std::current_exception()), std::nullopt));
            mCloseRequested = true;
            pump();
            read();
            return;
        }
        nlohmann::json hello = {{"type", "hello"},
                                {"session", mSessionId},
                                {"created", mCreated},
                                {"protocol_version", protocol::kStreamVersion}};
        if (auto s = mS.service.session(mSessionId)) hello["desc"] = protocol::toJson(s->desc);
        queueText(hello.dump());
        read();
    }

    void read() {
        mWs->async_read(mReadBuf,
                        beast::bind_front_handler(&WsConnection::onRead, shared_from_this()));
    }

    void onRead(beast::error_code ec, std::size_t) {
        if (ec) return finish();  // closed, reset, or over read_message_max (Beast sends 1009)
        ++mS.metrics.wsMessagesIn;
        if (!mWs->got_text()) {
            ++mS.metrics.wsErrors;
            queueText(errorText(ApiError(400, "bad_message", "binary messages are not accepted"),
                                std::nullopt));
        } else {
            onMessage(beast::buffers_to_string(mReadBuf.data()));
        }
        mReadBuf.consume(mReadBuf.size());
        read();
    }

    void onMessage(const std::string& text) {
        std::optional<std::uint64_t> seq;
        try {
            const protocol::ClientMessage m = protocol::parseClientMessage(text);
            if (m.hasSeq) seq = m.seq;
            using T = protocol::ClientMessageType;
            if (m.type == T::Stats) {
                queueText(statsText());
            } else if (m.type == T::Stream) {
                mS.service.updateSession(mSessionId, nullptr, m.fps, seq);
            } else {
                mS.service.updateSession(mSessionId, &m.patch, std::nullopt, seq);
            }
        } catch (...) {
            ++mS.metrics.wsErrors;
            if (!seq) {
                // Echo the seq of a message that failed later than its envelope, if it had one.
                auto j = nlohmann::json::parse(text, nullptr, false);
                if (j.is_object() && j.contains("seq") && j["seq"].is_number_unsigned())
                    seq = j["seq"].get<std::uint64_t>();
            }
            queueText(errorText(toApiError(std::current_exception()), seq));
        }
    }

    std::string statsText() const {
        nlohmann::json j = {{"type", "stats"},
                            {"session", mSessionId},
                            {"frames_sent", mFramesSent},
                            {"frames_dropped", mFramesDropped},
                            {"pending_bytes", mPendingBytes}};
        if (auto s = mS.service.session(mSessionId)) {
            j["input_seq"] = s->inputSeq;
            j["frames_rendered"] = s->framesRendered;
            j["watchers"] = s->watchers;
            j["fps"] = s->fps;
        }
        return j.dump();
    }

    void queueText(std::string t) {
        if (mClosed) return;
        // Bounded like the frame mailbox: a client that floods bad messages and never reads
        // the answers cannot make us hold more than this.
        if (mTexts.size() >= kMaxQueuedTexts) return;
        mTexts.push_back(std::move(t));
        pump();
    }

    void setPending(std::int64_t frames, std::int64_t bytes) {
        mS.metrics.pendingFrames += frames;
        mS.metrics.pendingBytes += bytes;
        mPendingBytes += bytes;
    }

    void onDeliver(std::shared_ptr<const EncodedFrame> frame) {
        if (mClosed || mSessionGone) return;
        // Encoders can finish out of order: never replace a newer frame with an older one.
        if (frame->frameId <= mLastFrameId) {
            if (!mMailbox) {
                // deliver() marked the mailbox full for this frame; it is not: let the session
                // render again (the render thread may be waiting for exactly this).
                mMailboxFull = false;
                mS.service.wake();
            }
            return;
        }
        mLastFrameId = frame->frameId;
        if (mMailbox) {
            // Latest wins: the unsent frame is dropped, never queued behind the new one.
            ++mS.metrics.framesDropped;
            ++mFramesDropped;
            setPending(-1, -static_cast<std::int64_t>(mMailbox->bytes));
        }
        mMailbox = std::move(frame);
        mMailboxFull = true;
        setPending(1, static_cast<std::int64_t>(mMailbox->bytes));
        pump();
    }

    void pump() {
        if (mWriting || mClosed || !mWs) return;
        if (!mTexts.empty()) {
            mWritingText = std::move(mTexts.front());
            mTexts.pop_front();
            mWriting = true;
            mWs->text(true);
            mWs->async_write(net::buffer(mWritingText),
                             beast::bind_front_handler(&WsConnection::onWrite, shared_from_this(),
                                                       false));
            return;
        }
        if (mCloseRequested) {
            mWriting = true;
            mWs->async_close(websocket::close_code::normal,
                             [self = shared_from_this()](beast::error_code) {
                                 self->mWriting = false;
                             });
            return;
        }
        if (!mCurrent && mMailbox) {
            mCurrent = std::move(mMailbox);
            mCurrentIndex = 0;
            mMailboxFull = false;
            mS.service.wake();  // there is room again: the session may render the next frame
        }
        if (mCurrent && mCurrentIndex < mCurrent->messages.size()) {
            mWriting = true;
            mWs->binary(true);
            mWs->async_write(net::buffer(*mCurrent->messages[mCurrentIndex]),
                             beast::bind_front_handler(&WsConnection::onWrite, shared_from_this(),
                                                       true));
        }
    }

    void onWrite(bool binary, beast::error_code ec, std::size_t bytes) {
        mWriting = false;
        if (ec) return finish();
        if (binary) {
            mS.metrics.bytesSent += bytes;
            if (++mCurrentIndex >= mCurrent->messages.size()) {
                ++mS.metrics.framesSent;
                ++mFramesSent;
                setPending(-1, -static_cast<std::int64_t>(mCurrent->bytes));
                mCurrent.reset();
            }
        } else {
            mWritingText.clear();
        }
        pump();
    }

    void finish() {
        if (mClosed) return;
        mClosed = true;
        mMailboxFull = true;  // never ask for frames again
        std::int64_t frames = 0, bytes = 0;
        if (mMailbox) ++frames, bytes += static_cast<std::int64_t>(mMailbox->bytes);
        if (mCurrent) ++frames, bytes += static_cast<std::int64_t>(mCurrent->bytes);
        setPending(-frames, -bytes);
        mMailbox.reset();
        mCurrent.reset();
        mTexts.clear();
        --mS.metrics.wsConnections;
        mS.service.detach(mSessionId, this);
    }

    NetServices& mS;
    std::optional<websocket::stream<beast::tcp_stream>> mWs;
    beast::flat_buffer mReadBuf;
    std::string mSessionId;
    bool mCreated = false;

    // Strand-only state.
    std::deque<std::string> mTexts;
    std::string mWritingText;
    std::shared_ptr<const EncodedFrame> mMailbox;  ///< the one-frame mailbox
    std::shared_ptr<const EncodedFrame> mCurrent;  ///< the frame being written, stage by stage
    std::size_t mCurrentIndex = 0;
    std::uint64_t mLastFrameId = 0;
    bool mWriting = false;
    bool mClosed = false;
    bool mCloseRequested = false;
    bool mSessionGone = false;
    std::uint64_t mFramesSent = 0;
    std::uint64_t mFramesDropped = 0;
    std::int64_t mPendingBytes = 0;

    std::atomic<bool> mMailboxFull{false};  ///< read by the render thread
};

// --- HTTP -----------------------------------------------------------------------------------

class HttpConnection : public std::enable_shared_from_this<HttpConnection> {
public:
    HttpConnection(tcp::socket&& socket, NetServices& s) : mStream(std::move(socket)), mS(s) {}

    void run() {
        net::dispatch(mStream.get_executor(),
                      beast::bind_front_handler(&HttpConnection::read, shared_from_this()));
    }

private:
    void read() {
        mParser.emplace();
        mParser->body_limit(mS.config.maxBodyBytes);
        mParser->header_limit(kHeaderLimit);
        mStream.expires_after(kHttpTimeout);
        http::async_read(mStream, mBuffer, *mParser,
                         beast::bind_front_handler(&HttpConnection::onRead, shared_from_this()));
    }

    void onRead(beast::error_code ec, std::size_t) {
        if (ec == http::error::end_of_stream) return shutdown();
        if (ec == http::error::body_limit || ec == http::error::header_limit) {
            ++mS.metrics.httpRequests;
            ++mS.metrics.httpErrors;
            return writeResponse(errorResponse(ApiError(413, "too_large",
                                                        "request over the size limit of " +
                                                            std::to_string(mS.config.maxBodyBytes) +
                                                            " bytes")),
                                 false, 11, false);
        }
        if (ec == beast::error::timeout || ec == net::error::operation_aborted ||
            ec == net::error::connection_reset || ec == net::error::eof)
            return shutdown();
        if (ec) {
            // Anything else is a malformed request: say so once, then drop the connection.
            ++mS.metrics.httpRequests;
            ++mS.metrics.httpErrors;
            return writeResponse(errorResponse(ApiError(400, "bad_request",
                                                        "malformed HTTP: " + ec.message())),
                                 false, 11, false);
        }
        http::request<http::string_body> req = mParser->release();
        const std::string_view target(req.target().data(), req.target().size());
        const auto qpos = target.find('?');
        const std::string path = percentDecode(target.substr(0, qpos));
        const std::string query =
            qpos == std::string_view::npos ? std::string() : std::string(target.substr(qpos + 1));

        if (websocket::is_upgrade(req)) return upgrade(std::move(req), path, query);

        Request r;
        r.method = std::string(req.method_string());
        r.path = path;
        r.query = parseQuery(query);
        for (const auto& f : req) {
            std::string name(f.name_string());
            for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
            r.headers.emplace_back(std::move(name), std::string(f.value()));
        }
        r.body = std::move(req.body());
        const bool keepAlive = req.keep_alive();
        const unsigned version = req.version();
        const bool head = req.method() == http::verb::head;
        auto self = shared_from_this();
        mS.api.handle(std::move(r), [self, keepAlive, version, head](Response res) {
            // Answers may come from the encoder pool: hop back onto this connection's strand.
            net::post(self->mStream.get_executor(),
                      [self, res = std::move(res), keepAlive, version, head]() mutable {
                          self->writeResponse(std::move(res), keepAlive, version, head);
                      });
        });
    }

    void upgrade(http::request<http::string_body> req, const std::string& path,
                 const std::string& query) {
        ++mS.metrics.httpRequests;
        auto conn = std::make_shared<WsConnection>(mS);
        std::string id;
        bool created = false;
        try {
            if (path != "/api/v1/stream")
                throw ApiError(404, "not_found", "WebSocket is served at /api/v1/stream");
            const auto q = parseQuery(query);
            if (auto it = q.find("session"); it != q.end()) {
                id = it->second;
                if (!mS.service.session(id))
                    throw ApiError(404, "unknown_session",
                                   "no session '" + id.substr(0, 64) + "'", "session");
            } else {
                id = mS.service.createSession(nullptr, 0.0, conn.get()).id;
                created = true;
            }
        } catch (...) {
            ++mS.metrics.httpErrors;
            return writeResponse(errorResponse(toApiError(std::current_exception())), false,
                                 req.version(), false);
        }
        mStream.expires_never();
        conn->start(std::move(mStream), std::move(req), std::move(id), created);
    }

    // After an error that ends the connection the client may still be sending (a body over the
    // limit): read and discard for a while before closing, or the kernel answers the unread
    // bytes with a reset that can destroy our error response before the client reads it.
    void drain() {
        beast::error_code ec;
        mStream.socket().shutdown(tcp::socket::shutdown_send, ec);
        mStream.expires_after(std::chrono::seconds(2));
        mDrainBuf.resize(16 * 1024);
        drainMore();
    }
    void drainMore() {
        mStream.async_read_some(net::buffer(mDrainBuf),
                                [self = shared_from_this()](beast::error_code e, std::size_t n) {
                                    self->mDrained += n;
                                    if (!e && self->mDrained < (8u << 20)) self->drainMore();
                                });
    }

    void writeResponse(Response r, bool keepAlive, unsigned version, bool head) {
        auto res = std::make_shared<http::response<http::string_body>>(
            static_cast<http::status>(r.status), version);
        res->set(http::field::server, "bodhi");
        if (!r.contentType.empty()) res->set(http::field::content_type, r.contentType);
        for (const auto& [k, v] : r.headers) res->set(k, v);
        res->keep_alive(keepAlive);
        const std::size_t n = r.body.size();
        res->body() = std::move(r.body);
        res->prepare_payload();
        if (head) {
            res->body().clear();
            res->content_length(n);
        }
        mStream.expires_after(kHttpTimeout);
        http::async_write(mStream, *res,
                          [self = shared_from_this(), res, keepAlive](beast::error_code ec,
                                                                      std::size_t) {
                              if (ec) return self->shutdown();
                              if (!keepAlive) return self->drain();
                              self->read();
                          });
    }

    void shutdown() {
        beast::error_code ec;
        mStream.socket().shutdown(tcp::socket::shutdown_send, ec);
    }

    beast::tcp_stream mStream;
    beast::flat_buffer mBuffer;
    std::optional<http::request_parser<http::string_body>> mParser;
    NetServices& mS;
    std::vector<char> mDrainBuf;
    std::size_t mDrained = 0;
};

}  // namespace

Listener::Listener(net::io_context& ioc, const std::string& host, int port, NetServices& s)
    : mIoc(ioc), mAcceptor(net::make_strand(ioc)), mBackoff(ioc), mServices(s) {
    const tcp::endpoint ep(net::ip::make_address(host), static_cast<unsigned short>(port));
    mAcceptor.open(ep.protocol());
    mAcceptor.set_option(net::socket_base::reuse_address(true));
    mAcceptor.bind(ep);
    mAcceptor.listen(net::socket_base::max_listen_connections);
    mPort = mAcceptor.local_endpoint().port();
}

void Listener::run() { accept(); }

void Listener::close() {
    net::post(mAcceptor.get_executor(), [self = shared_from_this()] {
        beast::error_code ec;
        self->mAcceptor.close(ec);
        self->mBackoff.cancel();
    });
}

void Listener::accept() {
    mAcceptor.async_accept(
        net::make_strand(mIoc), [self = shared_from_this()](beast::error_code ec,
                                                            tcp::socket socket) {
            if (!self->mAcceptor.is_open()) return;
            if (ec) {
                // E.g. out of file descriptors: back off instead of spinning on the error.
                if (ec == net::error::operation_aborted) return;
                self->mBackoff.expires_after(std::chrono::milliseconds(50));
                self->mBackoff.async_wait([self](beast::error_code e) {
                    if (!e) self->accept();
                });
                return;
            }
            // Frames are latency-critical: without this, Nagle holds a frame's last segment until
            // the client ACKs the previous one, which delayed ACK turns into one client input
            // period (or 40 ms) of added input-to-frame latency.
            beast::error_code nd;
            socket.set_option(tcp::no_delay(true), nd);
            std::make_shared<HttpConnection>(std::move(socket), self->mServices)->run();
            self->accept();
        });
}

}  // namespace bodhi::server
