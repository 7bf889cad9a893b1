#pragma once
// Owns the server's connection limits: how many connections are open, in total and per client
// address, and the reserves kept beside those limits (probation, monitoring, refusal waits).
// No sockets here: the listener asks it at accept, a ConnectionSlot gives a place back.
#include <map>
#include <mutex>
#include <string>

#include "server/Metrics.h"
#include "server/ServerConfig.h"

namespace bodhi::server {

/// Counts open connections, in total and per client address, against ServerConfig's limits.
/// A connection over a limit is not refused at once: a reserve of "probation" slots
/// (ServerConfig::probationConnections) lets
/// it send one request with a short deadline, and only GET /api/v1/health is answered there, so
/// health checks keep working while idle connections fill the regular slots. Beyond the reserve,
/// connections are answered at once from what they already sent (a health check: its status;
/// anything else: 503) and closed.
///
/// A refused connection still gets up to kRefusalWaitMs for its first bytes (at most
/// kRefusalWaits at once), so a health check whose request trails its handshake is not
/// mistaken for an idle flood. Its first bytes decide: `GET /api/v1/health` or `GET /metrics`
/// takes one of kMonitorReserve slots kept apart from every other limit and is answered by the
/// API as usual (auth included); anything else, or nothing in time, gets 503.
class ConnectionTracker {
public:
    enum class Admission { Regular, Probation, Monitor, Refused };

    explicit ConnectionTracker(const ServerConfig& c) : mConfig(c) {}
    Admission admit(const std::string& address);
    /// A slot of the monitoring reserve for a refused connection that asked for health or
    /// metrics: Monitor, or Refused when the reserve is taken.
    Admission admitMonitor();
    void release(const std::string& address, Admission a);
    /// A wait for a refused connection's first bytes: false when kRefusalWaits are running.
    bool beginRefusalWait();
    void endRefusalWait();

private:
    const ServerConfig& mConfig;
    std::mutex mMutex;
    std::map<std::string, int> mPerClient;
    int mRegular = 0;
    int mProbation = 0;
    int mMonitor = 0;
    int mRefusalWaits = 0;
};

/// One admitted connection's place in the tracker; gives it back when the last owner (the HTTP
/// connection, then the WebSocket it became) lets go.
struct ConnectionSlot {
    ConnectionSlot(ConnectionTracker& t, std::string addr, ConnectionTracker::Admission a,
                   Metrics& m)
        : tracker(t), address(std::move(addr)), admission(a), metrics(m) {
        ++metrics.connections;
    }
    ~ConnectionSlot() {
        tracker.release(address, admission);
        --metrics.connections;
    }
    ConnectionSlot(const ConnectionSlot&) = delete;
    ConnectionSlot& operator=(const ConnectionSlot&) = delete;
    ConnectionTracker& tracker;
    const std::string address;
    const ConnectionTracker::Admission admission;
    Metrics& metrics;
};

}  // namespace bodhi::server
