#include "server/Net.h"

#include <linux/sockios.h>
#include <sys/ioctl.h>
#include <sys/socket.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <deque>
#include <iostream>
#include <mutex>
#include <optional>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "protocol/Json.h"
#include "protocol/Stream.h"
#include "server/Log.h"
#include "server/TcpInfo.h"

namespace bodhi::server {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

namespace {

constexpr std::size_t kMaxQueuedTexts = 64;
constexpr std::uint32_t kHeaderLimit = 16 * 1024;
/// A connection over a limit gets this long to send its one request.
constexpr auto kProbationTimeout = std::chrono::seconds(1);
/// How often a socket over --max-bytes-in-flight looks again whether its bytes drained.
/// Doubling up to kFlightPollMax while it stays stalled: a thousand stalled sockets must not
/// cost 200 thousand wake-ups a second.
constexpr auto kFlightPoll = std::chrono::milliseconds(5);
constexpr auto kFlightPollMax = std::chrono::milliseconds(200);
/// Video access units a socket holds unsent before it gives up on them and waits for the next
/// key frame (it asks for one): rendering stops for a full mailbox, so more than a couple
/// means the client does not read at all.
constexpr std::size_t kMaxQueuedVideo = 4;

std::chrono::steady_clock::duration seconds(double s) {
    return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(s));
}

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

/// Bytes the kernel holds for this socket, sent but not acknowledged or not sent yet.
std::size_t kernelOutQueue(int fd) {
    int n = 0;
    if (::ioctl(fd, SIOCOUTQ, &n) != 0 || n < 0) return 0;
    return static_cast<std::size_t>(n);
}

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
               std::string sessionId, bool created, std::string subprotocol,
               std::shared_ptr<ConnectionSlot> slot) {
        mWs.emplace(std::move(stream));
        mRateTimer.emplace(mWs->get_executor());
        mReadTimer.emplace(mWs->get_executor());
        mFlightTimer.emplace(mWs->get_executor());
        mSlot = std::move(slot);
        mSessionId = std::move(sessionId);
        mCreated = created;
        mOpened = std::chrono::steady_clock::now();
        mTokens = mS.config.maxInputRate;
        mLastRefill = std::chrono::steady_clock::now();
        mReadTokens = readRate();
        mLastReadRefill = mLastRefill;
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
        mWs->async_accept(req,
                          beast::bind_front_handler(&WsConnection::onAccept, shared_from_this()));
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

    LinkReport link() const override {
        std::lock_guard lock(mLinkMutex);
        return mLinkReport;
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
        const auto readAt = std::chrono::steady_clock::now();  // where an input's path starts
        if (ec) return finish();  // closed, reset, or over read_message_max (Beast sends 1009)
        ++mS.metrics.wsMessagesIn;
        ++mMessagesIn;
        const std::size_t bytes = mReadBuf.size();
        if (!mWs->got_text()) {
            ++mS.metrics.wsErrors;
            queueText(errorText(ApiError(400, "bad_message", "binary messages are not accepted"),
                                std::nullopt));
        } else {
            onMessage(beast::buffers_to_string(mReadBuf.data()), readAt);
        }
        mReadBuf.consume(mReadBuf.size());
        refillRead();
        mReadTokens -= std::max<double>(1.0, double(bytes) / double(kInputReadUnitBytes));
        if (mReadTokens >= 1.0) return read();
        // The read allowance is spent: no read until it refills, so the client's bytes wait in
        // the kernel and TCP pushes back on it (ServerConfig.h, kInputReadFactor).
        ++mS.metrics.wsReadPauses;
        ++mReadPauses;
        mReadTimer->expires_after(seconds((1.0 - mReadTokens) / readRate()));
        mReadTimer->async_wait([self = shared_from_this()](beast::error_code e) {
            if (!e && !self->mClosed) self->read();
        });
    }

    double readRate() const { return double(mS.config.maxInputRate) * kInputReadFactor; }

    void refillRead() {
        const auto now = std::chrono::steady_clock::now();
        const double dt = std::chrono::duration<double>(now - mLastReadRefill).count();
        mLastReadRefill = now;
        mReadTokens = std::min(readRate(), mReadTokens + dt * readRate());
    }

    void onMessage(const std::string& text, std::chrono::steady_clock::time_point readAt) {
        protocol::ClientMessage m;
        try {
            m = protocol::parseClientMessage(text);
        } catch (...) {
            ++mS.metrics.wsErrors;
            queueText(errorText(toApiError(std::current_exception()), seqOf(text)));
            return;
        }
        refill();
        if (mTokens >= 1.0 && mDeferredCount == 0) {
            mTokens -= 1.0;
            apply(m, readAt);
            return;
        }
        // Over the rate: keep only the newest message of each type, applied as tokens come back
        // (latest wins, as it does for the session itself). The replaced ones are counted.
        auto& slot = mDeferred[static_cast<std::size_t>(m.type)];
        if (slot) {
            ++mS.metrics.wsCoalesced;
            ++mCoalesced;
        } else {
            ++mDeferredCount;
        }
        slot = Deferred{std::move(m), ++mArrival, readAt};
        armRateTimer();
    }

    static std::optional<std::uint64_t> seqOf(const std::string& text) {
        // Echo the seq of a message that failed later than its envelope, if it had one.
        auto j = nlohmann::json::parse(text, nullptr, false);
        if (j.is_object() && j.contains("seq") && j["seq"].is_number_unsigned())
            return j["seq"].get<std::uint64_t>();
        return std::nullopt;
    }

    void refill() {
        const auto now = std::chrono::steady_clock::now();
        const double dt = std::chrono::duration<double>(now - mLastRefill).count();
        mLastRefill = now;
        const double rate = mS.config.maxInputRate;
        mTokens = std::min(rate, mTokens + dt * rate);  // a burst of one second's worth
    }

    void armRateTimer() {
        if (mRateArmed || mClosed) return;
        mRateArmed = true;
        const double wait = std::max(0.0, (1.0 - mTokens) / mS.config.maxInputRate);
        mRateTimer->expires_after(seconds(wait));
        mRateTimer->async_wait([self = shared_from_this()](beast::error_code ec) {
            self->mRateArmed = false;
            if (!ec) self->applyDeferred();
        });
    }

    void applyDeferred() {
        if (mClosed) return;
        refill();
        while (mDeferredCount > 0 && mTokens >= 1.0) {
            // Oldest first, so the order of the kept messages is the order they came in.
            std::size_t pick = mDeferred.size();
            for (std::size_t i = 0; i < mDeferred.size(); ++i)
                if (mDeferred[i] &&
                    (pick == mDeferred.size() || mDeferred[i]->arrival < mDeferred[pick]->arrival))
                    pick = i;
            protocol::ClientMessage m = std::move(mDeferred[pick]->message);
            const auto readAt = mDeferred[pick]->readAt;
            mDeferred[pick].reset();
            --mDeferredCount;
            mTokens -= 1.0;
            apply(m, readAt);
        }
        if (mDeferredCount > 0) armRateTimer();
    }

    void apply(const protocol::ClientMessage& m, std::chrono::steady_clock::time_point readAt) {
        std::optional<std::uint64_t> seq;
        try {
            if (m.hasSeq) seq = m.seq;
            using T = protocol::ClientMessageType;
            if (m.type == T::Stats) {
                queueText(statsText());
            } else if (m.type == T::Keyframe) {
                mS.service.requestKeyframe(mSessionId, seq);
            } else if (m.type == T::Cut) {
                mS.service.updateSession(mSessionId, &m.patch, {}, seq, readAt, true);
            } else if (m.type == T::Stream) {
                mS.service.updateSession(mSessionId, nullptr, m.stream, seq, readAt);
            } else {
                mS.service.updateSession(mSessionId, &m.patch, {}, seq, readAt);
            }
        } catch (...) {
            ++mS.metrics.wsErrors;
            queueText(errorText(toApiError(std::current_exception()), seq));
        }
    }

    std::string statsText() const {
        nlohmann::json j = {{"type", "stats"},
                            {"session", mSessionId},
                            {"frames_sent", mFramesSent},
                            {"frames_dropped", mFramesDropped},
                            {"pending_bytes", mPendingBytes},
                            {"messages_coalesced", mCoalesced},
                            {"flight_pauses", mFlightPauses},
                            {"read_pauses", mReadPauses},
                            {"video_units_skipped", mVideoSkipped},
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
        // A video unit this socket cannot decode (it has not seen the key frame before it) is
        // skipped the same way, and a key frame asked for.
        const bool undecodable = frame->video && !frame->key && mAwaitKey;
        if (frame->frameId <= mLastFrameId || undecodable) {
            if (undecodable) {
                ++mVideoSkipped;
                if (!mKeyAsked) mS.service.requestKeyframe(mSessionId);
                mKeyAsked = true;
            }
            if (mMailbox.empty()) {
                // deliver() marked the mailbox full for this frame; it is not: let the session
                // render again (the render thread may be waiting for exactly this).
                mMailboxFull = false;
                mS.service.wake();
            }
            return;
        }
        mLastFrameId = frame->frameId;
        if (frame->key) mAwaitKey = mKeyAsked = false;
        // Latest wins: unsent pictures are dropped, never queued behind a new one. A video unit
        // needs every unit before it, so it queues behind them instead, unless it is a key frame
        // (nothing before it is needed) or the queue shows the client is not reading.
        const bool keepQueue = frame->video && !frame->key && mMailbox.size() < kMaxQueuedVideo;
        if (!keepQueue) dropMailbox();
        if (frame->video && !frame->key && !keepQueue) {
            mAwaitKey = true;
            mKeyAsked = true;
            ++mVideoSkipped;
            mS.service.requestKeyframe(mSessionId);
            mMailboxFull = false;
            mS.service.wake();
            return;
        }
        setPending(1, static_cast<std::int64_t>(frame->bytes));
        mMailbox.push_back(std::move(frame));
        mQueuedAt.push_back(std::chrono::steady_clock::now());
        mMailboxFull = true;
        pump();
    }

    void dropMailbox() {
        for (const auto& f : mMailbox) {
            ++mS.metrics.framesDropped;
            ++mFramesDropped;
            setPending(-1, -static_cast<std::int64_t>(f->bytes));
        }
        mMailbox.clear();
        mQueuedAt.clear();
    }

    void pump() {
        if (mWriting || mClosed || !mWs) return;
        if (!mTexts.empty()) {
            mWritingText = std::move(mTexts.front());
            mTexts.pop_front();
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
        if (!mCurrent && !mMailbox.empty()) {
            // A client that does not read must not get more than --max-bytes-in-flight queued
            // in the kernel: look at what the socket still holds before writing the next frame.
            // The mailbox stays full meanwhile, so the session is not rendered for this socket.
            // A session that adapts to its link keeps less there: what the link drains in
            // LinkMonitor::kTargetQueueMs, so a frame waits in the kernel no longer than that.
            const int fd = beast::get_lowest_layer(*mWs).socket().native_handle();
            const std::size_t queued = kernelOutQueue(fd);
            mLink.sample(std::chrono::steady_clock::now(), mBytesWritten, queued,
                         queued > 0 ? tcpDeliveryRate(fd) : std::nullopt);
            const std::size_t limit = mMailbox.front()->adapt
                                          ? mLink.flightLimit(mS.config.maxBytesInFlight,
                                                              mMailbox.front()->bytes)
                                          : mS.config.maxBytesInFlight;
            if (queued > limit) {
                if (!mFlightArmed) {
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
                }
                return;
            }
            mFlightWait = kFlightPoll;
            publishLink();
            mCurrent = std::move(mMailbox.front());
            mMailbox.pop_front();
            mCurrentQueuedAt = mQueuedAt.front();
            mQueuedAt.pop_front();
            mCurrentStarted = std::chrono::steady_clock::now();
            mCurrentIndex = 0;
            if (mMailbox.empty()) {
                mMailboxFull = false;
                mS.service.wake();  // there is room again: the session may render the next frame
            }
        }
        if (mCurrent && mCurrentIndex < mCurrent->messages.size()) {
            mWriting = true;
            mWs->binary(true);
            // The header goes from this socket's copy: the encoded message is shared by every
            // socket of the session, the input path's last marks are this socket's own.
            const auto& msg = *mCurrent->messages[mCurrentIndex];
            const std::size_t n = std::min(msg.size(), protocol::kFrameHeaderSize);
            std::copy_n(msg.begin(), n, mHeader.begin());
            if (n == protocol::kFrameHeaderSize) patchHeader();
            const std::array<net::const_buffer, 2> bufs{
                net::buffer(mHeader.data(), n), net::buffer(msg.data() + n, msg.size() - n)};
            mWs->async_write(
                bufs, beast::bind_front_handler(&WsConnection::onWrite, shared_from_this(), true));
        }
    }

    /// The input path (protocol::PathMark up to WriteStart, us after the read) and the previous
    /// frame's write time into mHeader.
    void patchHeader() {
        auto put = [&](std::size_t offset, std::uint32_t v) {
            for (std::size_t i = 0; i < 4; ++i)
                mHeader[offset + i] = static_cast<std::uint8_t>(v >> (8 * i));
        };
        auto us = [](std::chrono::steady_clock::duration d) {
            const auto v = std::chrono::duration_cast<std::chrono::microseconds>(d).count();
            return static_cast<std::uint32_t>(
                std::clamp<std::int64_t>(v, 0, protocol::kNoPath - 1));
        };
        if (const auto& p = mCurrent->path) {
            using protocol::PathMark;
            for (std::size_t i = 0; i < protocol::kHeaderPathMarks; ++i) {
                const auto m = static_cast<PathMark>(i);
                const auto at = m == PathMark::Queued       ? mCurrentQueuedAt
                                : m == PathMark::WriteStart ? mCurrentStarted
                                                            : (*p)[m];
                put(protocol::kPathOffset + 4 * i, us(at - p->read));
            }
        }
        put(protocol::kPrevWriteOffset, mPrevWriteUs);
    }

    /// The last byte of mCurrent is in the kernel: its input's path is complete.
    void frameWritten() {
        const auto now = std::chrono::steady_clock::now();
        mPrevWriteUs = static_cast<std::uint32_t>(
            std::chrono::duration_cast<std::chrono::microseconds>(now - mCurrentStarted).count());
        const auto& p = mCurrent->path;
        if (!p) return;
        using protocol::PathMark;
        std::array<double, protocol::kPathMarks> spans{};
        auto prev = p->read;
        for (std::size_t i = 0; i < protocol::kPathMarks; ++i) {
            const auto m = static_cast<PathMark>(i);
            const auto at = m == PathMark::Queued       ? mCurrentQueuedAt
                            : m == PathMark::WriteStart ? mCurrentStarted
                            : m == PathMark::Written    ? now
                                                        : (*p)[m];
            spans[i] = std::max(0.0, std::chrono::duration<double>(at - prev).count());
            prev = std::max(prev, at);
        }
        mS.metrics.addInputPath(spans);
    }

    void publishLink() {
        std::lock_guard lock(mLinkMutex);
        mLinkReport = mLink.report();
    }

    void onWrite(bool binary, beast::error_code ec, std::size_t bytes) {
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

    void finish() {
        if (mClosed) return;
        mClosed = true;
        mMailboxFull = true;  // never ask for frames again
        std::int64_t frames = 0, bytes = 0;
        for (const auto& f : mMailbox) ++frames, bytes += static_cast<std::int64_t>(f->bytes);
        if (mCurrent) ++frames, bytes += static_cast<std::int64_t>(mCurrent->bytes);
        setPending(-frames, -bytes);
        mMailbox.clear();
        mQueuedAt.clear();
        mCurrent.reset();
        mTexts.clear();
        for (auto& d : mDeferred) d.reset();
        mDeferredCount = 0;
        if (mRateTimer) mRateTimer->cancel();
        if (mReadTimer) mReadTimer->cancel();
        if (mFlightTimer) mFlightTimer->cancel();
        --mS.metrics.wsConnections;
        // One access-log line per WebSocket session, when it ends.
        log::info(
            "ws",
            {{"remote", mSlot ? mSlot->address : std::string("?")},
             {"session", mSessionId},
             {"created", mCreated},
             {"seconds",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - mOpened).count()},
             {"messages_in", mMessagesIn},
             {"frames_sent", mFramesSent},
             {"frames_dropped", mFramesDropped},
             {"messages_coalesced", mCoalesced},
             {"read_pauses", mReadPauses}});
        mS.service.detach(mSessionId, this);
    }

    struct Deferred {
        protocol::ClientMessage message;
        std::uint64_t arrival = 0;
        std::chrono::steady_clock::time_point readAt;
    };

    NetServices& mS;
    std::optional<websocket::stream<beast::tcp_stream>> mWs;
    std::optional<net::steady_timer> mRateTimer;
    std::optional<net::steady_timer> mReadTimer;  ///< resumes reading once the allowance refills
    std::optional<net::steady_timer> mFlightTimer;
    std::shared_ptr<ConnectionSlot> mSlot;
    beast::flat_buffer mReadBuf;
    std::string mSessionId;
    bool mCreated = false;
    std::chrono::steady_clock::time_point mOpened;
    std::uint64_t mMessagesIn = 0;

    // Input rate limit (strand-only): a token bucket and one deferred message per type.
    double mTokens = 0.0;
    std::chrono::steady_clock::time_point mLastRefill;
    std::array<std::optional<Deferred>, protocol::kClientMessageTypes> mDeferred;
    std::size_t mDeferredCount = 0;
    std::uint64_t mArrival = 0;
    std::uint64_t mCoalesced = 0;
    bool mRateArmed = false;
    // Read allowance (strand-only): kInputReadFactor x the input rate, a bucket of its own.
    double mReadTokens = 0.0;
    std::chrono::steady_clock::time_point mLastReadRefill;
    std::uint64_t mReadPauses = 0;
    bool mFlightArmed = false;
    std::chrono::milliseconds mFlightWait = kFlightPoll;
    std::uint64_t mFlightPauses = 0;

    // Strand-only state.
    std::deque<std::string> mTexts;
    std::string mWritingText;
    /// The mailbox: one picture (latest wins), or the video units not yet written, in order.
    std::deque<std::shared_ptr<const EncodedFrame>> mMailbox;
    std::shared_ptr<const EncodedFrame> mCurrent;  ///< the frame being written, stage by stage
    /// When each mailbox frame arrived on this strand (PathMark::Queued), in mailbox order.
    std::deque<std::chrono::steady_clock::time_point> mQueuedAt;
    std::chrono::steady_clock::time_point mCurrentQueuedAt, mCurrentStarted;
    std::array<std::uint8_t, protocol::kFrameHeaderSize> mHeader{};  ///< mCurrent's, patched
    std::uint32_t mPrevWriteUs = 0;  ///< the last frame's WriteStart to Written
    std::size_t mCurrentIndex = 0;
    std::uint64_t mLastFrameId = 0;
    bool mWriting = false;
    bool mClosed = false;
    bool mCloseRequested = false;
    bool mSessionGone = false;
    std::uint64_t mFramesSent = 0;
    std::uint64_t mFramesDropped = 0;
    std::int64_t mPendingBytes = 0;
    /// Video: until a key frame arrives, units are undecodable here and skipped.
    bool mAwaitKey = true;
    bool mKeyAsked = false;
    std::uint64_t mVideoSkipped = 0;
    std::uint64_t mBytesWritten = 0;  ///< every byte handed to the kernel, text and binary
    LinkMonitor mLink;
    mutable std::mutex mLinkMutex;
    LinkReport mLinkReport;  ///< mLink's report as of the last frame written (any thread reads)

    std::atomic<bool> mMailboxFull{false};  ///< read by the render thread
};

// --- HTTP ---------------------------------------------------------------------------------

class HttpConnection : public std::enable_shared_from_this<HttpConnection> {
public:
    HttpConnection(tcp::socket&& socket, NetServices& s, std::shared_ptr<ConnectionSlot> slot)
        : mStream(std::move(socket)), mS(s), mSlot(std::move(slot)) {}

    void run() {
        net::dispatch(mStream.get_executor(),
                      beast::bind_front_handler(&HttpConnection::read, shared_from_this()));
    }

private:
    /// Over a limit (probation or the monitoring reserve): one request, health or metrics only.
    bool onProbation() const {
        return mSlot->admission == ConnectionTracker::Admission::Probation ||
               mSlot->admission == ConnectionTracker::Admission::Monitor;
    }

    void read() {
        mParser.emplace();
        mParser->body_limit(mS.config.maxBodyBytes);
        mParser->header_limit(kHeaderLimit);
        // Headers must come quickly on a new connection (slow-header clients hold a slot for at
        // most this), a kept-alive one may idle longer; over a limit, one second.
        if (onProbation())
            mStream.expires_after(kProbationTimeout);
        else
            mStream.expires_after(
                seconds(mRequests == 0 ? mS.config.headerTimeoutS : mS.config.idleTimeoutS));
        http::async_read_header(
            mStream, mBuffer, *mParser,
            beast::bind_front_handler(&HttpConnection::onHeader, shared_from_this()));
    }

    void onHeader(beast::error_code ec, std::size_t) {
        if (ec) return onRead(ec, 0);
        if (!onProbation()) mStream.expires_after(seconds(mS.config.idleTimeoutS));
        http::async_read(mStream, mBuffer, *mParser,
                         beast::bind_front_handler(&HttpConnection::onRead, shared_from_this()));
    }

    void fail(const ApiError& e) {
        mStarted = std::chrono::steady_clock::now();
        mMethod = "-";
        mPath = "-";
        mRoute = "malformed";
        ++mS.metrics.httpRequests;
        ++mS.metrics.httpErrors;
        writeResponse(errorResponse(e), false, 11, false);
    }

    void onRead(beast::error_code ec, std::size_t) {
        if (ec == http::error::end_of_stream) return shutdown();
        if (ec == http::error::header_limit)
            return fail(ApiError(
                431, "header_too_large",
                "request headers over the limit of " + std::to_string(kHeaderLimit) + " bytes"));
        if (ec == http::error::body_limit)
            return fail(ApiError(413, "too_large",
                                 "request over the size limit of " +
                                     std::to_string(mS.config.maxBodyBytes) + " bytes"));
        if (ec == beast::error::timeout || ec == net::error::operation_aborted ||
            ec == net::error::connection_reset || ec == net::error::eof)
            return shutdown();
        if (ec) {
            // Anything else is a malformed request: say so once, then drop the connection.
            return fail(ApiError(400, "bad_request", "malformed HTTP: " + ec.message()));
        }
        ++mRequests;
        http::request<http::string_body> req = mParser->release();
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

        if (onProbation() && !(req.method() == http::verb::get &&
                               (path == "/api/v1/health" || path == "/metrics"))) {
            // Over a connection limit only health and metrics are answered (ConnectionTracker).
            ++mS.metrics.connectionsRefused;
            return fail(ApiError(503, "too_many_connections",
                                 "connection limit reached (--max-connections, "
                                 "--max-connections-per-client)",
                                 {}, 1));
        }
        if (websocket::is_upgrade(req)) return upgrade(std::move(req), std::move(path), query);

        Request r = toRequest(req, std::move(path), query);
        r.body = std::move(req.body());
        r.clientGone = [weak = weak_from_this()] {
            auto self = weak.lock();
            return !self || self->peerClosed();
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

    /// Whether the client closed (or reset) its side while its request waits for an answer:
    /// a non-blocking peek, which nothing else reads meanwhile (the next request is read only
    /// after this one's answer). As nginx does, a client that sent its request and then shut
    /// down its sending half counts as gone (HTTP/1.1 clients do not half-close).
    bool peerClosed() {
        char c;
        const ssize_t n = ::recv(mStream.socket().native_handle(), &c, 1, MSG_PEEK | MSG_DONTWAIT);
        return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
    }

    void upgrade(http::request<http::string_body> req, std::string path, const std::string& query) {
        ++mS.metrics.httpRequests;
        auto conn = std::make_shared<WsConnection>(mS);
        std::string id;
        bool created = false;
        const Request r = toRequest(req, std::move(path), query);
        std::string subprotocol;
        try {
            if (r.path != "/api/v1/stream")
                throw ApiError(404, "not_found", "WebSocket is served at /api/v1/stream");
            const Access& access = mS.api.access();
            access.checkHost(r);
            // Browsers send Origin on every WebSocket: the check that stops a page on another
            // site from opening a stream with the user's cookies, address or network position.
            access.checkOrigin(r);
            const std::string owner = access.authenticate(r, true);
            subprotocol = Access::subprotocol(r);
            if (mS.service.draining())
                throw ApiError(503, "shutting_down", "the server is shutting down", {}, 5);
            if (auto it = r.query.find("session"); it != r.query.end()) {
                id = it->second;
                // Another owner's session is indistinguishable from a missing one.
                auto s = mS.service.session(id);
                if (!s || s->ownerId != owner)
                    throw ApiError(404, "unknown_session", "no session '" + id.substr(0, 64) + "'",
                                   "session");
            } else {
                id = mS.service.createSession(nullptr, {}, conn.get(), owner).id;
                created = true;
            }
        } catch (...) {
            ++mS.metrics.httpErrors;
            Response res = errorResponse(toApiError(std::current_exception()));
            for (const auto& h : mS.api.access().corsHeaders(r)) res.headers.push_back(h);
            return writeResponse(std::move(res), false, req.version(), false);
        }
        mStream.expires_never();
        conn->start(std::move(mStream), std::move(req), std::move(id), created,
                    std::move(subprotocol), mSlot);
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
        mStream.expires_after(seconds(mS.config.idleTimeoutS));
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

    void shutdown() {
        beast::error_code ec;
        mStream.socket().shutdown(tcp::socket::shutdown_send, ec);
    }

    /// One line and one histogram sample per HTTP answer written (or failed to write).
    void accessLog(int status, std::size_t bytes, beast::error_code ec) {
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - mStarted).count();
        mS.metrics.addHttp(mRoute, mMethod, status, s);
        if (!log::enabled(log::Level::Info)) return;
        nlohmann::json f = {{"remote", mSlot->address}, {"method", mMethod}, {"path", mPath},
                            {"status", status},         {"bytes", bytes},    {"seconds", s}};
        if (ec) f["write_error"] = ec.message();
        log::info("http", f);
    }

    beast::tcp_stream mStream;
    beast::flat_buffer mBuffer;
    std::optional<http::request_parser<http::string_body>> mParser;
    NetServices& mS;
    std::shared_ptr<ConnectionSlot> mSlot;
    std::vector<char> mDrainBuf;
    std::size_t mDrained = 0;
    std::uint64_t mRequests = 0;
    bool mInFlight = false;
    std::chrono::steady_clock::time_point mStarted;
    std::string mMethod, mPath, mRoute;
};

/// Over every limit, reserve included, or accepted while the listener closes: answered without
/// waiting, so it costs one accept. A health check's request is usually in the socket by the
/// time it is accepted (it waited in the backlog): that one is still answered, with the
/// server's state; anything else gets 503 with `refusal`.
void refuse(tcp::socket& socket, bool healthy, const ApiError& refusal) {
    beast::error_code ec;
    socket.non_blocking(true, ec);
    std::array<char, 64> peek{};
    const std::size_t n = socket.read_some(net::buffer(peek), ec);
    const bool health = std::string_view(peek.data(), n).starts_with("GET /api/v1/health ");
    std::string res;
    if (health) {
        const std::string body = healthy ? R"({"status":"ok"})" : R"({"status":"draining"})";
        res = std::string(healthy ? "HTTP/1.1 200 OK" : "HTTP/1.1 503 Service Unavailable") +
              "\r\nServer: bodhi\r\nContent-Type: application/json\r\nConnection: close\r\n"
              "Content-Length: " +
              std::to_string(body.size()) + "\r\n\r\n" + body;
    } else {
        const std::string body = errorJson(refusal);
        res =
            "HTTP/1.1 503 Service Unavailable\r\nServer: bodhi\r\n"
            "Content-Type: application/json\r\nRetry-After: " +
            std::to_string(refusal.retryAfterS) +
            "\r\nConnection: close\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" +
            body;
    }
    socket.write_some(net::buffer(res), ec);  // a fresh socket's send buffer is empty
    socket.shutdown(tcp::socket::shutdown_both, ec);
    socket.close(ec);
}

/// Whether a connection's first bytes ask for what is answered over every limit.
bool asksForMonitoring(std::string_view first) {
    return first.starts_with("GET /api/v1/health ") || first.starts_with("GET /api/v1/health?") ||
           first.starts_with("GET /metrics ") || first.starts_with("GET /metrics?");
}

/// A connection over every limit whose first bytes are in (peeked, so they stay in the socket):
/// a health or metrics request takes a monitoring slot and is answered by the API, anything
/// else is refused. False, with the socket untouched, while nothing has arrived and the call
/// is not `final`.
bool answerOverLimit(tcp::socket& socket, NetServices& s, const std::string& address, bool final) {
    beast::error_code ec;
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

/// A connection over every limit that has sent nothing yet, waiting up to kRefusalWaitMs for
/// its first bytes (answerOverLimit then decides).
class RefusalWait : public std::enable_shared_from_this<RefusalWait> {
public:
    RefusalWait(tcp::socket&& socket, NetServices& s, std::string address)
        : mSocket(std::move(socket)),
          mTimer(mSocket.get_executor()),
          mS(s),
          mAddress(std::move(address)) {}
    ~RefusalWait() { mS.connections.endRefusalWait(); }

    void start() {
        mTimer.expires_after(std::chrono::milliseconds(kRefusalWaitMs));
        mTimer.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (!ec) self->decide();
        });
        mSocket.async_wait(tcp::socket::wait_read,
                           [self = shared_from_this()](beast::error_code) { self->decide(); });
    }

private:
    void decide() {
        if (mDecided) return;
        mDecided = true;
        mTimer.cancel();
        answerOverLimit(mSocket, mS, mAddress, true);
    }

    tcp::socket mSocket;
    net::steady_timer mTimer;
    NetServices& mS;
    std::string mAddress;
    bool mDecided = false;
};

}  // namespace

ConnectionTracker::Admission ConnectionTracker::admitMonitor() {
    std::lock_guard lock(mMutex);
    if (mMonitor >= mConfig.monitorConnections) return Admission::Refused;
    ++mMonitor;
    return Admission::Monitor;
}

bool ConnectionTracker::beginRefusalWait() {
    std::lock_guard lock(mMutex);
    if (mRefusalWaits >= mConfig.refusalWaits) return false;
    ++mRefusalWaits;
    return true;
}

void ConnectionTracker::endRefusalWait() {
    std::lock_guard lock(mMutex);
    --mRefusalWaits;
}

ConnectionTracker::Admission ConnectionTracker::admit(const std::string& address) {
    std::lock_guard lock(mMutex);
    int& mine = mPerClient[address];
    if (mRegular < mConfig.maxConnections && mine < mConfig.maxConnectionsPerClient) {
        ++mRegular;
        ++mine;
        return Admission::Regular;
    }
    if (mine == 0) mPerClient.erase(address);
    if (mProbation < mConfig.probationConnections) {
        ++mProbation;
        return Admission::Probation;
    }
    return Admission::Refused;
}

void ConnectionTracker::release(const std::string& address, Admission a) {
    std::lock_guard lock(mMutex);
    if (a == Admission::Probation) {
        --mProbation;
        return;
    }
    if (a == Admission::Monitor) {
        --mMonitor;
        return;
    }
    if (a != Admission::Regular) return;
    --mRegular;
    auto it = mPerClient.find(address);
    if (it != mPerClient.end() && --it->second <= 0) mPerClient.erase(it);
}

namespace {
/// --host as an address: an IP literal ("[::1]" too) or localhost, which binds 127.0.0.1.
net::ip::address listenAddress(const std::string& host) {
    if (host == "localhost") return net::ip::address_v4::loopback();
    std::string literal = host;
    if (literal.size() > 2 && literal.front() == '[' && literal.back() == ']')
        literal = literal.substr(1, literal.size() - 2);
    beast::error_code ec;
    const auto a = net::ip::make_address(literal, ec);
    if (ec)
        throw std::runtime_error("--host '" + host +
                                 "' is neither an IP address nor localhost: " + ec.message());
    return a;
}
}  // namespace

Listener::Listener(net::io_context& ioc, const std::string& host, int port, NetServices& s)
    : mIoc(ioc), mAcceptor(net::make_strand(ioc)), mBackoff(ioc), mServices(s) {
    const tcp::endpoint ep(listenAddress(host), static_cast<unsigned short>(port));
    mAcceptor.open(ep.protocol());
    mAcceptor.set_option(net::socket_base::reuse_address(true));
    mAcceptor.bind(ep);
    mAcceptor.listen(net::socket_base::max_listen_connections);
    mPort = mAcceptor.local_endpoint().port();
}

void Listener::run() {
    accept();
}

void Listener::close() {
    net::post(mAcceptor.get_executor(), [self = shared_from_this()] {
        beast::error_code ec;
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
    mAcceptor.async_accept(net::make_strand(mIoc), [self = shared_from_this()](beast::error_code ec,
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
        NetServices& s = self->mServices;
        beast::error_code addrEc;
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
            return self->accept();
        }
        auto slot = std::make_shared<ConnectionSlot>(s.connections, address, admission, s.metrics);
        // Frames are latency-critical: without this, Nagle holds a frame's last segment until
        // the client ACKs the previous one, which delayed ACK turns into one client input
        // period (or 40 ms) of added input-to-frame latency.
        beast::error_code nd;
        socket.set_option(tcp::no_delay(true), nd);
        std::make_shared<HttpConnection>(std::move(socket), s, std::move(slot))->run();
        self->accept();
    });
}

}  // namespace bodhi::server
