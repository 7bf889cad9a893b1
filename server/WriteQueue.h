#pragma once
// Owns what one WebSocket has yet to write: its text answers (bounded) and its frame mailbox,
// which holds one picture (latest wins) or the video units not yet written, in order, with the
// key-frame state that decides which units this socket can still decode. No socket, no
// metrics, no session: the connection writes what it takes from here and counts what `offer`
// reports. Strand-only (not thread-safe).
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "server/RenderService.h"

namespace bodhi::server {

class WriteQueue {
public:
    using Clock = std::chrono::steady_clock;
    using Frame = std::shared_ptr<const EncodedFrame>;

    /// Texts held unsent at most: a client that floods bad messages and never reads the
    /// answers cannot make the server hold more than this.
    static constexpr std::size_t kMaxTexts = 64;
    /// Video access units held unsent before the socket gives up on them and waits for the
    /// next key frame (asking for one): rendering stops for a full mailbox, so more than a
    /// couple means the client does not read at all.
    static constexpr std::size_t kMaxVideo = 4;

    /// False when kMaxTexts wait already (the text is dropped).
    bool pushText(std::string text);
    std::optional<std::string> popText();

    /// What offering a frame did.
    struct Offered {
        bool queued = false;         ///< the frame is in the mailbox now
        bool askKey = false;         ///< the session should code a key frame next
        std::vector<Frame> dropped;  ///< unsent frames it replaced (latest wins)
    };
    /// A frame of the session, `now` on this strand. Frames older than the newest offered are
    /// refused (encoders finish out of order), as are video units this socket cannot decode
    /// (it has not seen the key frame before them).
    Offered offer(Frame frame, Clock::time_point now);

    bool empty() const { return mMailbox.empty(); }
    const EncodedFrame& front() const { return *mMailbox.front().frame; }
    /// The oldest frame in the mailbox and when it was offered (PathMark::Queued).
    struct Queued {
        Frame frame;
        Clock::time_point queuedAt;
    };
    Queued take();
    /// Empties the mailbox and the texts; returns the frames that were in the mailbox.
    std::vector<Frame> clear();

    std::uint64_t videoSkipped() const { return mVideoSkipped; }

private:
    std::vector<Frame> dropAll();

    std::deque<std::string> mTexts;
    std::deque<Queued> mMailbox;
    std::uint64_t mLastFrameId = 0;
    /// Video: until a key frame arrives, units are undecodable here and skipped.
    bool mAwaitKey = true;
    bool mKeyAsked = false;
    std::uint64_t mVideoSkipped = 0;
};

}  // namespace bodhi::server
