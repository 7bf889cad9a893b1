#pragma once
// Owns one WebSocket session connection: the accept of the upgrade, the hello, reading client
// messages under the input limits (InputLimiter) and applying them to the session, and writing
// what the session sends (WriteQueue: texts, then the frame mailbox) under --max-bytes-in-flight
// and the link monitor's bound, each frame's header stamped with this socket's marks
// (FrameStamp). The render and encoder threads reach it through FrameSink; everything else runs
// on its strand.
#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>
#include <boost/beast/websocket/stream.hpp>

#include "server/FrameStamp.h"
#include "server/InputLimiter.h"
#include "server/LinkAdapter.h"
#include "server/NetServices.h"
#include "server/StampedStream.h"
#include "server/WriteQueue.h"

namespace bodhi::server {

class WsConnection : public FrameSink, public std::enable_shared_from_this<WsConnection> {
public:
    explicit WsConnection(NetServices& s);
    // Must not call into RenderService: the last reference may drop under its lock.
    ~WsConnection() override = default;

    /// Takes over an upgraded HTTP connection: answers the upgrade `req` and streams session
    /// `sessionId` (`created` for this socket).
    void start(boost::beast::tcp_stream&& stream,
               boost::beast::http::request<boost::beast::http::string_body> req,
               std::string sessionId, bool created, std::string subprotocol,
               std::shared_ptr<ConnectionSlot> slot);

    // FrameSink: called from render/encoder threads; everything hops onto the strand.
    bool wantsFrame() const override { return !mMailboxFull.load(); }
    void deliver(std::shared_ptr<const EncodedFrame> frame) override;
    void sendText(std::string text) override;
    LinkReport link() const override;
    void sessionEnded() override;

private:
    using Clock = std::chrono::steady_clock;

    void onAccept(boost::beast::error_code ec);
    void read();
    void onRead(boost::beast::error_code ec, std::size_t);
    void onMessage(const std::string& text, InputArrival arrival);
    void armRateTimer();
    void applyDeferred();
    void apply(const protocol::ClientMessage& m, InputArrival arrival);
    std::string statsText() const;
    void queueText(std::string t);
    void setPending(std::int64_t frames, std::int64_t bytes);
    void dropped(const std::vector<WriteQueue::Frame>& frames);
    void onDeliver(std::shared_ptr<const EncodedFrame> frame);
    void pump();
    /// Whether the kernel holds more than this socket may have in flight before the next frame
    /// (then a timer looks again).
    bool overFlightLimit();
    void startNextFrame();
    void writeCurrent();
    void frameWritten();
    void publishLink();
    void onWrite(bool binary, boost::beast::error_code ec, std::size_t bytes);
    void finish();
    void logEnd() const;

    NetServices& mS;
    std::optional<boost::beast::websocket::stream<StampedStream>> mWs;
    std::optional<boost::asio::steady_timer> mRateTimer;
    std::optional<boost::asio::steady_timer> mReadTimer;  ///< resumes reading once allowed
    std::optional<boost::asio::steady_timer> mFlightTimer;
    std::shared_ptr<ConnectionSlot> mSlot;
    boost::beast::flat_buffer mReadBuf;
    std::string mSessionId;
    bool mCreated = false;
    Clock::time_point mOpened;
    std::uint64_t mMessagesIn = 0;

    // Strand-only state.
    InputLimiter mInput;
    bool mRateArmed = false;
    bool mFlightArmed = false;
    std::chrono::milliseconds mFlightWait;
    std::uint64_t mFlightPauses = 0;
    WriteQueue mQueue;
    std::string mWritingText;
    std::shared_ptr<const EncodedFrame> mCurrent;  ///< the frame being written, stage by stage
    SocketMarks mCurrentMarks;
    FrameHeaderBytes mHeader{};      ///< mCurrent's, stamped
    std::uint32_t mPrevWriteUs = 0;  ///< the last frame's WriteStart to Written
    std::size_t mCurrentIndex = 0;
    bool mWriting = false;
    bool mClosed = false;
    bool mCloseRequested = false;
    bool mSessionGone = false;
    std::uint64_t mFramesSent = 0;
    std::uint64_t mFramesDropped = 0;
    std::int64_t mPendingBytes = 0;
    std::uint64_t mBytesWritten = 0;  ///< every byte handed to the kernel, text and binary
    LinkMonitor mLink;
    mutable std::mutex mLinkMutex;
    LinkReport mLinkReport;  ///< mLink's report as of the last frame written (any thread reads)

    std::atomic<bool> mMailboxFull{false};  ///< read by the render thread
};

}  // namespace bodhi::server
