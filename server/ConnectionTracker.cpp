#include "server/ConnectionTracker.h"

namespace bodhi::server {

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

}  // namespace bodhi::server
