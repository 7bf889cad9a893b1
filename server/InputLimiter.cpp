#include "server/InputLimiter.h"

#include <algorithm>

#include "server/ServerConfig.h"
#include "server/SocketHelpers.h"

namespace bodhi::server {

InputLimiter::InputLimiter(double messagesPerS, double readFactor, Clock::time_point now)
    : mRate(messagesPerS),
      mReadRate(messagesPerS * readFactor),
      mTokens(messagesPerS),
      mLastRefill(now),
      mReadTokens(mReadRate),
      mLastReadRefill(now) {}

void InputLimiter::refill(Clock::time_point now) {
    const double dt = std::chrono::duration<double>(now - mLastRefill).count();
    mLastRefill = now;
    mTokens = std::min(mRate, mTokens + dt * mRate);  // a burst of one second's worth
}

bool InputLimiter::admit(Clock::time_point now) {
    refill(now);
    if (mTokens < 1.0 || mDeferredCount != 0) return false;
    mTokens -= 1.0;
    return true;
}

bool InputLimiter::defer(protocol::ClientMessage m, InputArrival arrival) {
    auto& slot = mDeferred[static_cast<std::size_t>(m.type)];
    const bool replaced = slot.has_value();
    if (replaced)
        ++mCoalesced;
    else
        ++mDeferredCount;
    slot = Deferred{std::move(m), ++mArrival, arrival};
    return replaced;
}

std::vector<InputLimiter::Deferred> InputLimiter::takeDue(Clock::time_point now) {
    refill(now);
    std::vector<Deferred> due;
    while (mDeferredCount > 0 && mTokens >= 1.0) {
        // Oldest first, so the order of the kept messages is the order they came in.
        std::size_t pick = mDeferred.size();
        for (std::size_t i = 0; i < mDeferred.size(); ++i)
            if (mDeferred[i] &&
                (pick == mDeferred.size() || mDeferred[i]->arrival < mDeferred[pick]->arrival))
                pick = i;
        due.push_back(std::move(*mDeferred[pick]));
        mDeferred[pick].reset();
        --mDeferredCount;
        mTokens -= 1.0;
    }
    return due;
}

InputLimiter::Clock::duration InputLimiter::untilToken() const {
    return secondsToDuration(std::max(0.0, (1.0 - mTokens) / mRate));
}

void InputLimiter::clear() {
    for (auto& d : mDeferred) d.reset();
    mDeferredCount = 0;
}

std::optional<InputLimiter::Clock::duration> InputLimiter::chargeRead(std::size_t bytes,
                                                                      Clock::time_point now) {
    const double dt = std::chrono::duration<double>(now - mLastReadRefill).count();
    mLastReadRefill = now;
    mReadTokens = std::min(mReadRate, mReadTokens + dt * mReadRate);
    mReadTokens -= std::max<double>(1.0, double(bytes) / double(kInputReadUnitBytes));
    if (mReadTokens >= 1.0) return std::nullopt;
    ++mReadPauses;
    return secondsToDuration((1.0 - mReadTokens) / mReadRate);
}

}  // namespace bodhi::server
