#pragma once
// Owns a WebSocket's input limits (ServerConfig::maxInputRate): a token bucket for the messages
// applied, one deferred message per type while over it (latest wins, oldest type first), and
// the read allowance (kInputReadFactor x the rate, a bucket of its own) that stops reading so
// TCP pushes back on a flooding client. Time comes in as arguments: no timers, no socket, so a
// test drives it with a clock of its own. Strand-only (not thread-safe).
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "protocol/Stream.h"
#include "server/InputArrival.h"

namespace bodhi::server {

class InputLimiter {
public:
    using Clock = std::chrono::steady_clock;

    /// A message over the rate, kept until a token comes back.
    struct Deferred {
        protocol::ClientMessage message;
        std::uint64_t arrival = 0;
        InputArrival when;  ///< its arrival in the kernel and its read
    };

    /// `messagesPerS` messages a second, a burst of one second's worth; reads of
    /// `readFactor` x that, a unit per kInputReadUnitBytes. Both buckets start full at `now`.
    InputLimiter(double messagesPerS, double readFactor, Clock::time_point now);

    /// A parsed message arrived at `now`: true when it may be applied at once (it took a
    /// token). False when tokens are out or older messages wait: it is then deferred().
    bool admit(Clock::time_point now);
    /// Keeps `m` as its type's deferred message. True when it replaced an older one (coalesced).
    bool defer(protocol::ClientMessage m, InputArrival arrival);
    /// The deferred messages whose tokens are there at `now`, oldest first (each took a token).
    std::vector<Deferred> takeDue(Clock::time_point now);
    bool hasDeferred() const { return mDeferredCount > 0; }
    /// How long until the next token (0 when one is there): when to look again for deferred ones.
    Clock::duration untilToken() const;
    /// Forgets every deferred message (the connection closed).
    void clear();

    /// A message of `bytes` was read at `now`: charges the read allowance. Empty while reading
    /// may go on; else how long to pause before the next read.
    std::optional<Clock::duration> chargeRead(std::size_t bytes, Clock::time_point now);

    std::uint64_t coalesced() const { return mCoalesced; }
    std::uint64_t readPauses() const { return mReadPauses; }

private:
    void refill(Clock::time_point now);

    double mRate;
    double mReadRate;
    double mTokens;
    Clock::time_point mLastRefill;
    std::array<std::optional<Deferred>, protocol::kClientMessageTypes> mDeferred;
    std::size_t mDeferredCount = 0;
    std::uint64_t mArrival = 0;
    std::uint64_t mCoalesced = 0;
    double mReadTokens;
    Clock::time_point mLastReadRefill;
    std::uint64_t mReadPauses = 0;
};

}  // namespace bodhi::server
