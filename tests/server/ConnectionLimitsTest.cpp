// The connection limits without sockets: ConnectionTracker's admissions and reserves, what a
// refused connection is answered from its first bytes, and --host's parsing.
#include <gtest/gtest.h>

#include <string>

#include "server/ConnectionTracker.h"
#include "server/Listener.h"
#include "server/Refusal.h"

using namespace bodhi::server;
using Admission = ConnectionTracker::Admission;

namespace {

/// Small limits, so each reserve is reached in a few admissions: 3 in all, 2 a client, a
/// reserve of 1 for probation and for monitoring, 2 refusal waits.
ServerConfig smallLimits() {
    ServerConfig c;
    c.maxConnections = 3;
    c.maxConnectionsPerClient = 2;
    c.probationConnections = c.monitorConnections = 1;
    c.refusalWaits = 2;
    return c;
}

}  // namespace

TEST(ConnectionTracker, APerClientLimitSendsTheThirdToProbationAndThenRefuses) {
    const ServerConfig c = smallLimits();
    ConnectionTracker t(c);
    EXPECT_EQ(t.admit("a"), Admission::Regular);
    EXPECT_EQ(t.admit("a"), Admission::Regular);
    EXPECT_EQ(t.admit("a"), Admission::Probation);
    EXPECT_EQ(t.admit("a"), Admission::Refused);
    // Another address still has room under the total.
    EXPECT_EQ(t.admit("b"), Admission::Regular);
    EXPECT_EQ(t.admit("c"), Admission::Refused);  // total of 3 reached, probation taken
    t.release("a", Admission::Probation);
    EXPECT_EQ(t.admit("c"), Admission::Probation);
}

TEST(ConnectionTracker, AReleasedSlotIsAdmittedAgainForTheSameClient) {
    const ServerConfig c = smallLimits();
    ConnectionTracker t(c);
    EXPECT_EQ(t.admit("a"), Admission::Regular);
    EXPECT_EQ(t.admit("a"), Admission::Regular);
    t.release("a", Admission::Regular);
    EXPECT_EQ(t.admit("a"), Admission::Regular);
    // Refused admissions hold nothing: releasing one changes no count.
    t.release("a", Admission::Refused);
    EXPECT_EQ(t.admit("a"), Admission::Probation);
}

TEST(ConnectionTracker, TheMonitoringReserveAndRefusalWaitsAreBoundedApart) {
    const ServerConfig c = smallLimits();
    ConnectionTracker t(c);
    EXPECT_EQ(t.admitMonitor(), Admission::Monitor);
    EXPECT_EQ(t.admitMonitor(), Admission::Refused);
    t.release("x", Admission::Monitor);
    EXPECT_EQ(t.admitMonitor(), Admission::Monitor);
    // The monitor slot does not count against the regular limits.
    for (int i = 0; i < 2; ++i) EXPECT_EQ(t.admit("a"), Admission::Regular);
    EXPECT_TRUE(t.beginRefusalWait());
    EXPECT_TRUE(t.beginRefusalWait());
    EXPECT_FALSE(t.beginRefusalWait());
    t.endRefusalWait();
    EXPECT_TRUE(t.beginRefusalWait());
}

TEST(ConnectionSlot, GivesItsPlaceBackAndCountsOpenConnections) {
    const ServerConfig c = smallLimits();
    ConnectionTracker t(c);
    Metrics m;
    {
        ConnectionSlot a(t, "a", t.admit("a"), m);
        ConnectionSlot b(t, "a", t.admit("a"), m);
        EXPECT_EQ(m.connections.load(), 2);
        EXPECT_EQ(t.admit("a"), Admission::Probation);
        t.release("a", Admission::Probation);
    }
    EXPECT_EQ(m.connections.load(), 0);
    EXPECT_EQ(t.admit("a"), Admission::Regular);
}

TEST(Refusal, OnlyHealthAndMetricsRequestsAskForMonitoring) {
    EXPECT_TRUE(asksForMonitoring("GET /api/v1/health HTTP/1.1\r\n"));
    EXPECT_TRUE(asksForMonitoring("GET /api/v1/health?x=1 HTTP/1.1"));
    EXPECT_TRUE(asksForMonitoring("GET /metrics HTTP/1.1"));
    EXPECT_TRUE(asksForMonitoring("GET /metrics?a HTTP/1.1"));
    EXPECT_FALSE(asksForMonitoring("GET /api/v1/healthz HTTP/1.1"));
    EXPECT_FALSE(asksForMonitoring("POST /api/v1/health HTTP/1.1"));
    EXPECT_FALSE(asksForMonitoring("GET /metrics"));  // the request line is not complete yet
    EXPECT_FALSE(asksForMonitoring(""));
}

TEST(Refusal, AHealthCheckGetsTheServerStateAndAnythingElseA503WithRetryAfter) {
    const ApiError busy(503, "too_many_connections", "connection limit reached", {}, 7);
    const std::string ok = refusalResponse("GET /api/v1/health HTTP/1.1\r\n", true, busy);
    EXPECT_TRUE(ok.starts_with("HTTP/1.1 200 OK\r\n")) << ok;
    EXPECT_TRUE(ok.ends_with("\r\n\r\n{\"status\":\"ok\"}")) << ok;
    EXPECT_NE(ok.find("Content-Length: 15\r\n"), std::string::npos) << ok;
    const std::string draining = refusalResponse("GET /api/v1/health HTTP/1.1", false, busy);
    EXPECT_TRUE(draining.starts_with("HTTP/1.1 503 ")) << draining;
    EXPECT_TRUE(draining.ends_with("{\"status\":\"draining\"}")) << draining;
    const std::string other = refusalResponse("GET /api/v1/info HTTP/1.1", true, busy);
    EXPECT_TRUE(other.starts_with("HTTP/1.1 503 ")) << other;
    EXPECT_NE(other.find("Retry-After: 7\r\n"), std::string::npos) << other;
    const std::string body = errorJson(busy);
    EXPECT_TRUE(other.ends_with("\r\n\r\n" + body)) << other;
    EXPECT_NE(other.find("Content-Length: " + std::to_string(body.size()) + "\r\n"),
              std::string::npos);
}

TEST(Listener, HostIsAnAddressLiteralOrLocalhost) {
    EXPECT_EQ(listenAddress("localhost").to_string(), "127.0.0.1");
    EXPECT_EQ(listenAddress("0.0.0.0").to_string(), "0.0.0.0");
    EXPECT_EQ(listenAddress("[::1]").to_string(), "::1");
    EXPECT_EQ(listenAddress("::").to_string(), "::");
    EXPECT_THROW(listenAddress("example.com"), std::runtime_error);
    EXPECT_THROW(listenAddress("[]"), std::runtime_error);
}
