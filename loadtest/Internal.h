#pragma once
// Between Run.cpp (the network side) and Loadtest.cpp (flags, figures, output).
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "loadtest/Loadtest.h"

namespace bodhi::loadtest {

struct Target {
    std::string host;
    std::string port;
};
/// "http://host:port" (port defaults to 80; "[::1]" brackets are stripped). Throws
/// std::invalid_argument on anything else.
Target parseUrl(const std::string& url);

struct RawRun {
    std::vector<WorkerResult> workers;    ///< latencyMs holds the window's samples, unsorted
    std::vector<TimelinePoint> timeline;  ///< without the latency columns
    std::vector<std::tuple<float, bool, float>> timedSamples;  ///< (t s, rest?, ms), whole run
    std::map<int, std::uint64_t> restStatus;
    double windowStartS = 0;
    bool hardStopped = false;  ///< some worker was still busy at the hard stop
};
RawRun runWorkers(const Options& o, const Target& target);

/// A plain HTTP GET with a short timeout (info, metrics). Empty on any failure.
std::string httpGet(const Target& target, const std::string& path);

}  // namespace bodhi::loadtest
