// A WebSocket's input limits on a clock of the test's own: the message rate with its
// one-second burst, latest-wins deferral per message type, and the read allowance.
#include <gtest/gtest.h>

#include "server/InputLimiter.h"
#include "server/ServerConfig.h"

using namespace bodhi::server;
using namespace std::chrono_literals;
using bodhi::protocol::ClientMessage;
using bodhi::protocol::ClientMessageType;

namespace {

const auto t0 = InputLimiter::Clock::time_point{} + 1h;

ClientMessage message(ClientMessageType type, std::uint64_t seq) {
    ClientMessage m;
    m.type = type;
    m.seq = seq;
    m.hasSeq = true;
    return m;
}

}  // namespace

TEST(InputLimiter, ABurstOfOneSecondsWorthIsAdmittedThenMessagesWait) {
    InputLimiter l(10, kInputReadFactor, t0);
    for (int i = 0; i < 10; ++i) EXPECT_TRUE(l.admit(t0)) << i;
    EXPECT_FALSE(l.admit(t0));
    // A token comes back every 1/10 s.
    EXPECT_NEAR(std::chrono::duration<double>(l.untilToken()).count(), 0.1, 1e-6);
    EXPECT_TRUE(l.admit(t0 + 100ms));
    EXPECT_FALSE(l.admit(t0 + 100ms));
}

TEST(InputLimiter, OverTheRateOnlyTheNewestOfEachTypeIsKeptAndAppliedOldestFirst) {
    InputLimiter l(2, kInputReadFactor, t0);
    EXPECT_TRUE(l.admit(t0));
    EXPECT_TRUE(l.admit(t0));
    EXPECT_FALSE(l.admit(t0));
    EXPECT_FALSE(l.defer(message(ClientMessageType::Camera, 3), {t0, t0}));
    EXPECT_FALSE(l.defer(message(ClientMessageType::Light, 4), {t0, t0}));
    EXPECT_TRUE(l.defer(message(ClientMessageType::Camera, 5), {t0, t0}));  // replaces seq 3
    EXPECT_EQ(l.coalesced(), 1u);
    // While messages wait, a new one waits behind them even with a token back.
    EXPECT_FALSE(l.admit(t0 + 500ms));
    EXPECT_TRUE(l.takeDue(t0).empty());
    const auto due = l.takeDue(t0 + 1s);
    ASSERT_EQ(due.size(), 2u);
    // The light came before the camera that replaced seq 3: arrival order of the kept ones.
    EXPECT_EQ(due[0].message.seq, 4u);
    EXPECT_EQ(due[1].message.seq, 5u);
    EXPECT_FALSE(l.hasDeferred());
}

TEST(InputLimiter, TokensDueAreTakenOneByOne) {
    InputLimiter l(1, kInputReadFactor, t0);
    EXPECT_TRUE(l.admit(t0));
    l.defer(message(ClientMessageType::Camera, 1), {t0, t0});
    l.defer(message(ClientMessageType::Light, 2), {t0, t0});
    EXPECT_EQ(l.takeDue(t0 + 1s).size(), 1u);  // one token back: one message
    EXPECT_TRUE(l.hasDeferred());
    EXPECT_EQ(l.takeDue(t0 + 2s).size(), 1u);
    l.defer(message(ClientMessageType::Camera, 3), {t0, t0});
    l.clear();
    EXPECT_FALSE(l.hasDeferred());
    EXPECT_TRUE(l.takeDue(t0 + 10s).empty());
}

TEST(InputLimiter, ReadsPauseOnceTheAllowanceIsSpentAndLargeMessagesCostMore) {
    InputLimiter l(4, 2, t0);  // 8 read units a second
    for (int i = 0; i < 7; ++i) EXPECT_FALSE(l.chargeRead(10, t0).has_value()) << i;
    const auto pause = l.chargeRead(10, t0);
    ASSERT_TRUE(pause.has_value());
    EXPECT_NEAR(std::chrono::duration<double>(*pause).count(), 1.0 / 8.0, 1e-6);
    EXPECT_EQ(l.readPauses(), 1u);
    // Refilled after a second; one message of 4 units' bytes spends half of it.
    EXPECT_FALSE(l.chargeRead(4 * kInputReadUnitBytes, t0 + 1s).has_value());
    EXPECT_FALSE(l.chargeRead(3 * kInputReadUnitBytes, t0 + 1s).has_value());
    EXPECT_TRUE(l.chargeRead(1, t0 + 1s).has_value());
}
