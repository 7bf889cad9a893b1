// pickDueSession alone: which session the render thread serves next, with sinks that say
// whether they have room, and no server.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>

#include "server/Session.h"

namespace bodhi::server {
namespace {

using Clock = Session::Clock;
using std::chrono::milliseconds;

struct Sink : FrameSink {
    bool room = true;
    bool wantsFrame() const override { return room; }
    void deliver(std::shared_ptr<const EncodedFrame>) override {}
    void sendText(std::string) override {}
    void sessionEnded() override {}
};

struct Sessions {
    SessionMap map;
    std::vector<std::shared_ptr<Sink>> sinks;
    /// A watched session at rest (its last version rendered).
    Session& add(const std::string& id) {
        auto s = std::make_shared<Session>();
        s->id = id;
        s->renderedVersion = s->version;
        auto sink = std::make_shared<Sink>();
        s->sinks.push_back(sink);
        sinks.push_back(sink);
        map[id] = s;
        return *s;
    }
};

const auto kFits = [](const core::FrameDesc&) { return true; };

std::string picked(Sessions& s, const std::string& last, Clock::time_point now,
                   Clock::time_point& wake, bool* refined = nullptr) {
    const DueSession d = pickDueSession(s.map, last, now, wake, kFits);
    if (refined) *refined = d.refined;
    return d.session ? d.session->id : std::string("none");
}

TEST(SessionScheduler, ChangedSessionsAreServedRoundRobinAfterTheLastOne) {
    Sessions s;
    for (const char* id : {"a", "b", "c"}) ++s.add(id).version;
    const auto now = Clock::now();
    auto wake = now + std::chrono::hours(1);
    EXPECT_EQ(picked(s, "a", now, wake), "b");
    EXPECT_EQ(picked(s, "b", now, wake), "c");
    EXPECT_EQ(picked(s, "c", now, wake), "a");  // wraps around
}

TEST(SessionScheduler, ASessionWithoutRoomOrWithTwoEncodesInFlightWaits) {
    Sessions s;
    ++s.add("a").version;
    ++s.add("b").version;
    s.sinks[0]->room = false;
    s.map["b"]->encodesInFlight = kMaxEncodesPerSession;
    const auto now = Clock::now();
    auto wake = now + std::chrono::hours(1);
    EXPECT_EQ(picked(s, "", now, wake), "none");
    s.map["b"]->encodesInFlight = 1;
    EXPECT_EQ(picked(s, "", now, wake), "b");
}

TEST(SessionScheduler, AContinuousStreamIsDueAtItsCadenceAndSaysWhen) {
    Sessions s;
    Session& a = s.add("a");
    const auto now = Clock::now();
    a.stream.fps = 30.0;
    a.nextDue = now + milliseconds(20);
    auto wake = now + std::chrono::hours(1);
    EXPECT_EQ(picked(s, "", now, wake), "none");
    EXPECT_EQ(wake, a.nextDue);
    EXPECT_EQ(picked(s, "", a.nextDue, wake), "a");
}

TEST(SessionScheduler, ARestingViewIsRefinedOnceItsRestIsOverAndNewInputGoesFirst) {
    Sessions s;
    Session& a = s.add("a");
    const auto now = Clock::now();
    a.stream.refineMs = 100.0;
    a.frameCostMs = 80.0;  // the rest is the larger of 100 ms and twice that
    a.doneAt = now;
    auto wake = now + std::chrono::hours(1);
    bool refined = false;
    EXPECT_EQ(picked(s, "", now + milliseconds(100), wake, &refined), "none");
    EXPECT_EQ(wake, now + milliseconds(160));
    EXPECT_EQ(picked(s, "", now + milliseconds(160), wake, &refined), "a");
    EXPECT_TRUE(refined);
    ++s.add("b").version;  // new input elsewhere beats the refinement
    EXPECT_EQ(picked(s, "", now + milliseconds(160), wake, &refined), "b");
    EXPECT_FALSE(refined);
}

TEST(SessionScheduler, ARefinementOverTheLimitsIsMarkedDoneAndNotRendered) {
    Sessions s;
    Session& a = s.add("a");
    const auto now = Clock::now();
    a.stream.refineMs = 10.0;
    a.doneAt = now - milliseconds(50);
    auto wake = now + std::chrono::hours(1);
    const DueSession d =
        pickDueSession(s.map, "", now, wake, [](const core::FrameDesc&) { return false; });
    EXPECT_EQ(d.session, nullptr);
    EXPECT_EQ(a.refinedVersion, a.version);
    EXPECT_EQ(picked(s, "", now, wake), "none");  // not tried again
}

// Once every encode thread has a job waiting, a session with a frame in flight waits too: a
// second frame would only queue behind them (and its input with it).
TEST(SessionScheduler, OnceEveryEncodeThreadHasAJobWaitingASessionHasOneFrameInFlight) {
    EXPECT_EQ(framesInFlightAllowed(0, 4), kMaxEncodesPerSession);
    EXPECT_EQ(framesInFlightAllowed(3, 4), kMaxEncodesPerSession);
    EXPECT_EQ(framesInFlightAllowed(4, 4), 1);
    EXPECT_EQ(framesInFlightAllowed(1, 0), 1);
    Sessions s;
    Session& a = s.add("a");
    ++a.version;
    a.encodesInFlight = 1;
    const auto now = Clock::now();
    auto wake = now + std::chrono::hours(1);
    EXPECT_EQ(pickDueSession(s.map, "", now, wake, kFits, framesInFlightAllowed(0, 2)).session.get(),
              s.map["a"].get());
    EXPECT_EQ(pickDueSession(s.map, "", now, wake, kFits, framesInFlightAllowed(2, 2)).session,
              nullptr);
    a.encodesInFlight = 0;
    EXPECT_EQ(pickDueSession(s.map, "", now, wake, kFits, framesInFlightAllowed(2, 2)).session.get(),
              s.map["a"].get());
}

}  // namespace
}  // namespace bodhi::server
