#include "server/WsConnection.h"

#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "protocol/Json.h"
#include "protocol/Stream.h"
#include "server/Log.h"
#include "server/SocketHelpers.h"
#include "server/TcpInfo.h"

namespace bodhi::server {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;

namespace {

/// How often a socket over --max-bytes-in-flight looks again whether its bytes drained.
/// Doubling up to kFlightPollMax while it stays stalled: a thousand stalled sockets must not
/// cost 200 thousand wake-ups a second.
constexpr auto kFlightPoll = std::chrono::milliseconds(5);
constexpr auto kFlightPollMax = std::chrono::milliseconds(200);

std::string errorText(const ApiError& e, const std::optional<std::uint64_t>& seq) {
    nlohmann::json j = nlohmann::json::parse(errorJson(e));
    j["type"] = "error";
    if (seq) j["seq"] = *seq;
    return j.dump();
}

/// The seq of a message that failed later than its envelope, if it had one, to echo.
std::optional<std::uint64_t> seqOf(const std::string& text) {
    auto j = nlohmann::json::parse(text, nullptr, false);
    if (j.is_object() && j.contains("seq") && j["seq"].is_number_unsigned())
        return j["seq"].get<std::uint64_t>();
    return std::nullopt;
}

}  // namespace

WsConnection::WsConnection(NetServices& s)
    : mS(s),
      mInput(s.config.maxInputRate, kInputReadFactor, Clock::now()),
      mFlightWait(kFlightPoll) {}

void WsConnection::start(beast::tcp_stream&& stream, http::request<http::string_body> req,
                         std::string sessionId, bool created, std::string subprotocol,
                         std::shared_ptr<ConnectionSlot> slot) {
    mWs.emplace(std::move(stream));
    mRateTimer.emplace(mWs->get_executor());
    mReadTimer.emplace(mWs->get_executor());
    mFlightTimer.emplace(mWs->get_executor());
    mSlot = std::move(slot);
    mSessionId = std::move(sessionId);
    mCreated = created;
    mOpened = Clock::now();
    beast::get_lowest_layer(*mWs).expires_never();  // the websocket keeps its own timeouts
    mWs->set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    mWs->read_message_max(mS.config.maxBodyBytes);
    // A frame goes to the kernel as one WebSocket frame in as few writes as the send buffer
    // allows. Beast's default splits a message into 4 KB frames, each its own write: a
    // 400 KB JPEG became 100 syscalls, 100 handler round trips on this strand and, with
    // TCP_NODELAY, up to 100 segments of 4 KB. The congestion window counts segments: a
    // frame of small ones needs many windows of acknowledgements to leave instead of one,
    // and waits on each acknowledgement the client delays (its delayed-ACK timer is 40 ms).
    mWs->auto_fragment(false);
    mWs->set_option(websocket::stream_base::decorator(
        [subprotocol = std::move(subprotocol)](websocket::response_type& res) {
            res.set(http::field::server, "bodhi");
            // Only ever "bodhi": the token a browser offered beside it is never echoed.
            if (!subprotocol.empty()) res.set(http::field::sec_websocket_protocol, subprotocol);
        }));
    ++mS.metrics.wsConnections;
    mWs->async_accept(req, beast::bind_front_handler(&WsConnection::onAccept, shared_from_this()));
}

void WsConnection::deliver(std::shared_ptr<const EncodedFrame> frame) {
    mMailboxFull = true;
    net::post(mWs->get_executor(), [self = shared_from_this(), frame = std::move(frame)] {
        self->onDeliver(std::move(frame));
    });
}

void WsConnection::sendText(std::string text) {
    net::post(mWs->get_executor(), [self = shared_from_this(), t = std::move(text)]() mutable {
        self->queueText(std::move(t));
    });
}

LinkReport WsConnection::link() const {
    std::lock_guard lock(mLinkMutex);
    return mLinkReport;
}

void WsConnection::sessionEnded() {
    net::post(mWs->get_executor(), [self = shared_from_this()] {
        self->mSessionGone = true;
        self->queueText(R"({"type":"session_ended"})");
        self->mCloseRequested = true;
        self->pump();
    });
}

void WsConnection::onAccept(beast::error_code ec) {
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

void WsConnection::read() {
    mWs->async_read(mReadBuf, beast::bind_front_handler(&WsConnection::onRead, shared_from_this()));
}

void WsConnection::onRead(beast::error_code ec, std::size_t) {
    // An input's path starts when the kernel received its last bytes (the read that completed
    // the message brought them, or an earlier one whose bytes Beast kept).
    const auto readAt = Clock::now();
    const InputArrival arrival{mWs->next_layer().lastArrival().value_or(readAt), readAt};
    if (ec) return finish();  // closed, reset, or over read_message_max (Beast sends 1009)
    ++mS.metrics.wsMessagesIn;
    ++mMessagesIn;
    const std::size_t bytes = mReadBuf.size();
    if (!mWs->got_text()) {
        ++mS.metrics.wsErrors;
        queueText(errorText(ApiError(400, "bad_message", "binary messages are not accepted"),
                            std::nullopt));
    } else {
        onMessage(beast::buffers_to_string(mReadBuf.data()), arrival);
    }
    mReadBuf.consume(mReadBuf.size());
    const auto pause = mInput.chargeRead(bytes, Clock::now());
    if (!pause) return read();
    // The read allowance is spent: no read until it refills, so the client's bytes wait in
    // the kernel and TCP pushes back on it (ServerConfig.h, kInputReadFactor).
    ++mS.metrics.wsReadPauses;
    mReadTimer->expires_after(*pause);
    mReadTimer->async_wait([self = shared_from_this()](beast::error_code e) {
        if (!e && !self->mClosed) self->read();
    });
}

void WsConnection::onMessage(const std::string& text, InputArrival arrival) {
    protocol::ClientMessage m;
    try {
        m = protocol::parseClientMessage(text);
    } catch (...) {
        ++mS.metrics.wsErrors;
        queueText(errorText(toApiError(std::current_exception()), seqOf(text)));
        return;
    }
    if (mInput.admit(Clock::now())) return apply(m, arrival);
    // Over the rate: keep only the newest message of each type, applied as tokens come back
    // (latest wins, as it does for the session itself). The replaced ones are counted.
    if (mInput.defer(std::move(m), arrival)) ++mS.metrics.wsCoalesced;
    armRateTimer();
}

void WsConnection::armRateTimer() {
    if (mRateArmed || mClosed) return;
    mRateArmed = true;
    mRateTimer->expires_after(mInput.untilToken());
    mRateTimer->async_wait([self = shared_from_this()](beast::error_code ec) {
        self->mRateArmed = false;
        if (!ec) self->applyDeferred();
    });
}

void WsConnection::applyDeferred() {
    if (mClosed) return;
    for (const auto& d : mInput.takeDue(Clock::now())) apply(d.message, d.when);
    if (mInput.hasDeferred()) armRateTimer();
}

void WsConnection::apply(const protocol::ClientMessage& m, InputArrival arrival) {
    std::optional<std::uint64_t> seq;
    try {
        if (m.hasSeq) seq = m.seq;
        using T = protocol::ClientMessageType;
        if (m.type == T::Stats) {
            queueText(statsText());
        } else if (m.type == T::Keyframe) {
            mS.service.requestKeyframe(mSessionId, seq);
        } else if (m.type == T::Cut) {
            mS.service.updateSession(mSessionId, &m.patch, {}, seq, arrival, true);
        } else if (m.type == T::Stream) {
            mS.service.updateSession(mSessionId, nullptr, m.stream, seq, arrival);
        } else {
            mS.service.updateSession(mSessionId, &m.patch, {}, seq, arrival);
        }
    } catch (...) {
        ++mS.metrics.wsErrors;
        queueText(errorText(toApiError(std::current_exception()), seq));
    }
}

std::string WsConnection::statsText() const {
    nlohmann::json j = {{"type", "stats"},
                        {"session", mSessionId},
                        {"frames_sent", mFramesSent},
                        {"frames_dropped", mFramesDropped},
                        {"pending_bytes", mPendingBytes},
                        {"messages_coalesced", mInput.coalesced()},
                        {"flight_pauses", mFlightPauses},
                        {"read_pauses", mInput.readPauses()},
                        {"video_units_skipped", mQueue.videoSkipped()},
                        {"socket",
                         {{"drain_kbps", mLink.report().drainBytesPerS * 8.0 / 1000.0},
                          {"queue_ms", mLink.report().queueMs},
                          {"bytes_written", mBytesWritten}}}};
    if (auto s = mS.service.session(mSessionId)) {
        // The session's own state as GET /api/v1/sessions/{id} shows it, less id and desc.
        nlohmann::json state = toJson(*s);
        state.erase("id");
        state.erase("desc");
        j.update(state);
    }
    return j.dump();
}

void WsConnection::queueText(std::string t) {
    if (mClosed) return;
    if (mQueue.pushText(std::move(t))) pump();
}

void WsConnection::setPending(std::int64_t frames, std::int64_t bytes) {
    mS.metrics.pendingFrames += frames;
    mS.metrics.pendingBytes += bytes;
    mPendingBytes += bytes;
}

/// Unsent frames a newer one replaced.
void WsConnection::dropped(const std::vector<WriteQueue::Frame>& frames) {
    for (const auto& f : frames) {
        ++mS.metrics.framesDropped;
        ++mFramesDropped;
        setPending(-1, -static_cast<std::int64_t>(f->bytes));
    }
}

void WsConnection::onDeliver(std::shared_ptr<const EncodedFrame> frame) {
    if (mClosed || mSessionGone) return;
    const auto bytes = static_cast<std::int64_t>(frame->bytes);
    const WriteQueue::Offered o = mQueue.offer(std::move(frame), Clock::now());
    dropped(o.dropped);
    if (o.askKey) mS.service.requestKeyframe(mSessionId);
    if (o.queued) {
        setPending(1, bytes);
        mMailboxFull = true;
        return pump();
    }
    if (mQueue.empty()) {
        // deliver() marked the mailbox full for this frame; it is not: let the session
        // render again (the render thread may be waiting for exactly this).
        mMailboxFull = false;
        mS.service.wake();
    }
}

void WsConnection::pump() {
    if (mWriting || mClosed || !mWs) return;
    if (auto text = mQueue.popText()) {
        mWritingText = std::move(*text);
        mWriting = true;
        mWs->text(true);
        mWs->async_write(
            net::buffer(mWritingText),
            beast::bind_front_handler(&WsConnection::onWrite, shared_from_this(), false));
        return;
    }
    if (mCloseRequested) {
        mWriting = true;
        mWs->async_close(
            websocket::close_code::normal,
            [self = shared_from_this()](beast::error_code) { self->mWriting = false; });
        return;
    }
    if (!mCurrent && !mQueue.empty()) {
        if (overFlightLimit()) return;
        startNextFrame();
    }
    if (mCurrent && mCurrentIndex < mCurrent->messages.size()) writeCurrent();
}

bool WsConnection::overFlightLimit() {
    // A client that does not read must not get more than --max-bytes-in-flight queued
    // in the kernel: look at what the socket still holds before writing the next frame.
    // The mailbox stays full meanwhile, so the session is not rendered for this socket.
    // A session that adapts to its link keeps less there: what the link drains in
    // LinkMonitor::kTargetQueueMs, so a frame waits in the kernel no longer than that.
    const int fd = beast::get_lowest_layer(*mWs).socket().native_handle();
    const std::size_t queued = kernelOutQueue(fd);
    mLink.sample(Clock::now(), mBytesWritten, queued,
                 queued > 0 ? tcpPath(fd) : std::nullopt);
    const std::size_t limit =
        mQueue.front().adapt ? mLink.flightLimit(mS.config.maxBytesInFlight, mQueue.front().bytes)
                             : mS.config.maxBytesInFlight;
    if (queued <= limit) {
        mFlightWait = kFlightPoll;
        publishLink();
        return false;
    }
    if (mFlightArmed) return true;
    if (mFlightWait == kFlightPoll) {  // counted once a pause, not once a poll
        ++mFlightPauses;
        ++mS.metrics.wsFlightPauses;
        mLink.stalled();
    }
    publishLink();
    mFlightArmed = true;
    mFlightTimer->expires_after(mFlightWait);
    mFlightWait = std::min(mFlightWait * 2, kFlightPollMax);
    mFlightTimer->async_wait([self = shared_from_this()](beast::error_code) {
        self->mFlightArmed = false;
        self->pump();
    });
    return true;
}

void WsConnection::startNextFrame() {
    WriteQueue::Queued next = mQueue.take();
    mCurrent = std::move(next.frame);
    mCurrentMarks = {next.queuedAt, Clock::now()};
    mCurrentIndex = 0;
    if (mQueue.empty()) {
        mMailboxFull = false;
        mS.service.wake();  // there is room again: the session may render the next frame
    }
}

void WsConnection::writeCurrent() {
    mWriting = true;
    mWs->binary(true);
    // The header goes from this socket's copy: the encoded message is shared by every
    // socket of the session, the input path's last marks are this socket's own.
    const auto& msg = *mCurrent->messages[mCurrentIndex];
    const std::size_t n = std::min(msg.size(), protocol::kFrameHeaderSize);
    std::copy_n(msg.begin(), n, mHeader.begin());
    if (n == protocol::kFrameHeaderSize)
        stampHeader(mHeader, mCurrent->path, mCurrentMarks, mPrevWriteUs);
    const std::array<net::const_buffer, 2> bufs{net::buffer(mHeader.data(), n),
                                                net::buffer(msg.data() + n, msg.size() - n)};
    mWs->async_write(bufs,
                     beast::bind_front_handler(&WsConnection::onWrite, shared_from_this(), true));
}

/// The last byte of mCurrent is in the kernel: its input's path is complete.
void WsConnection::frameWritten() {
    const auto now = Clock::now();
    mPrevWriteUs = static_cast<std::uint32_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(now - mCurrentMarks.writeStart)
            .count());
    if (const auto& p = mCurrent->path) mS.metrics.addInputPath(pathSpans(*p, mCurrentMarks, now));
}

void WsConnection::publishLink() {
    std::lock_guard lock(mLinkMutex);
    mLinkReport = mLink.report();
}

void WsConnection::onWrite(bool binary, beast::error_code ec, std::size_t bytes) {
    mWriting = false;
    if (ec) return finish();
    mBytesWritten += bytes;
    if (binary) {
        mS.metrics.bytesSent += bytes;
        if (mCurrentIndex < mCurrent->formats.size())
            mS.metrics.addSent(mCurrent->formats[mCurrentIndex], bytes);
        if (++mCurrentIndex >= mCurrent->messages.size()) {
            frameWritten();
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

void WsConnection::finish() {
    if (mClosed) return;
    mClosed = true;
    mMailboxFull = true;  // never ask for frames again
    std::int64_t frames = 0, bytes = 0;
    for (const auto& f : mQueue.clear()) ++frames, bytes += static_cast<std::int64_t>(f->bytes);
    if (mCurrent) ++frames, bytes += static_cast<std::int64_t>(mCurrent->bytes);
    setPending(-frames, -bytes);
    mCurrent.reset();
    mInput.clear();
    if (mRateTimer) mRateTimer->cancel();
    if (mReadTimer) mReadTimer->cancel();
    if (mFlightTimer) mFlightTimer->cancel();
    --mS.metrics.wsConnections;
    logEnd();
    mS.service.detach(mSessionId, this);
}

/// One access-log line per WebSocket session, when it ends.
void WsConnection::logEnd() const {
    log::info("ws", {{"remote", mSlot ? mSlot->address : std::string("?")},
                     {"session", mSessionId},
                     {"created", mCreated},
                     {"seconds", std::chrono::duration<double>(Clock::now() - mOpened).count()},
                     {"messages_in", mMessagesIn},
                     {"frames_sent", mFramesSent},
                     {"frames_dropped", mFramesDropped},
                     {"messages_coalesced", mInput.coalesced()},
                     {"read_pauses", mInput.readPauses()}});
}

}  // namespace bodhi::server
