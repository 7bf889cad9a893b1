#pragma once
// `bodhi loadtest`: N WebSocket sessions orbiting the camera at a set input rate and/or a REST
// render hammer at a set concurrency, against one server or a load balancer in front of several.
// Latency is input-to-frame: the client stamps each camera message with a seq and the server
// echoes the newest seq a frame reflects in its BODH header (protocol/PROTOCOL.md).
#include <array>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "protocol/Stream.h"

#include <nlohmann/json.hpp>

namespace bodhi::loadtest {

// Hard bounds: a load test is a tool pointed at our own servers, never an open-ended flood.
inline constexpr int kMaxSessions = 512;
inline constexpr int kMaxRestConcurrency = 256;
inline constexpr double kMaxDurationS = 3600.0;
inline constexpr double kMaxInputHz = 240.0;
inline constexpr int kMaxThreads = 32;

struct Options {
    std::string url = "http://127.0.0.1:8080";
    std::vector<std::string> allowHosts;  ///< hosts besides loopback the run may target
    int sessions = 1;                     ///< WebSocket sessions
    double inputHz = 30.0;                ///< camera messages per second per session
    /// Inputs on a timer, as a user dragging sends them, each one measured: the latency of
    /// input N is the first frame echoing a seq >= N (a merged input waits for the frame that
    /// answers a later one, as the user does). Off: only the inputs a frame echoes are sampled.
    bool openLoop = false;
    double streamFps = 0.0;  ///< 0: render on change (each input); else continuous
    /// false: POST /api/v1/sessions with the desc, join it, DELETE it at the end. true: let the
    /// socket create its session (it starts at the default desc; ends with the socket).
    bool socketSessions = false;
    int width = 640;
    int height = 360;
    nlohmann::json desc = nlohmann::json::object();  ///< extra FrameDesc patch for every frame
    /// The sessions' frame format (jpeg, png or h264: an H.264 stream of the final stage);
    /// empty: whatever --desc says, else the server's default.
    std::string format;
    /// false: the sessions ask the server not to adapt to their links ("adapt": false), so every
    /// frame is sent as asked even when the client reads slowly.
    bool adapt = true;
    double orbitDegPerS = 45.0;
    int restConcurrency = 0;  ///< REST POST /api/v1/render loops
    double durationS = 10.0;  ///< measured window, after ramp and warm-up
    double rampS = 0.0;       ///< sessions and REST workers start evenly spread over this
    double warmupS = 1.0;     ///< after the ramp, before measuring (first frames, shader caches)
    int threads = 2;          ///< client I/O threads
    /// The client's I/O threads poll instead of sleeping in the kernel, so the time a thread
    /// takes to wake up for a frame is not in the latency it measures (a core each).
    bool spin = false;
    double minFps = -1.0;     ///< < 0: unchecked. Each session's fps (REST-only: aggregate req/s)
    double maxP99Ms = -1.0;   ///< < 0: unchecked. Aggregate p99 of sessions and of REST
    long maxErrors = -1;      ///< < 0: unchecked
    std::string jsonPath;
    std::string csvPath;
    bool progress = true;  ///< a line a second on stderr
};

struct Percentiles {
    std::size_t count = 0;
    double p50 = 0, p95 = 0, p99 = 0, max = 0, mean = 0;
};
/// Nearest-rank percentiles (so p50 <= p95 <= p99 <= max always holds). Sorts `v`.
Percentiles percentiles(std::vector<float>& v);

/// One frame's input as the client saw it and as the server's header split it.
struct PathSample {
    float clientMs = 0;  ///< the echoed input's send to the frame's arrival
    /// Server spans up to each PathMark from the one before (the first from the input's receipt
    /// in the server's kernel), ms;
    /// Written's comes with the next frame's header (-1 until then).
    std::array<float, protocol::kPathMarks> stageMs{};
};

/// One WebSocket session or one REST worker. Figures count the measured window only.
struct WorkerResult {
    bool rest = false;
    int index = 0;
    std::string sessionId;  ///< WebSocket: from the server's hello
    bool connected = false;
    double windowS = 0;        ///< seconds of the window this worker was running
    std::uint64_t frames = 0;  ///< distinct frames (WS) or 200 responses (REST) in the window
    std::uint64_t bytes = 0;
    std::uint64_t inputsSent = 0;     ///< camera messages (WS) or requests (REST) in the window
    std::uint64_t inputsEchoed = 0;   ///< distinct seqs a frame came back with (the rest merged)
    std::int64_t serverDropped = -1;  ///< from the session's stats reply; -1 when none came
    std::uint64_t busy = 0;           ///< REST 503s
    std::uint64_t errors = 0;
    std::string lastError;
    std::vector<float> latencyMs;  ///< window samples
    Percentiles latency;
    /// Frames that echo an input the server followed (header version 3), in the window.
    std::vector<PathSample> paths;
    /// WebSocket: from opening the socket (the upgrade request) to its first frame; -1 if none.
    double firstFrameMs = -1;
    double fps() const { return windowS > 0 ? static_cast<double>(frames) / windowS : 0.0; }
};

/// The server's split over a run's frames (PathSample), each span as percentiles.
struct PathSplit {
    std::size_t frames = 0;  ///< samples with every span known
    std::array<Percentiles, protocol::kPathMarks> stage;
    Percentiles server;       ///< read to last byte in the kernel
    Percentiles client;       ///< the same frames' client latency
    Percentiles unaccounted;  ///< client minus server: network both ways, client reads
    double coverage = 0;      ///< sum of server over sum of client spans
};

struct TimelinePoint {
    double t = 0;  ///< seconds since the start of the run
    double fps = 0, mbps = 0, restRps = 0;
    int connected = 0;
    std::uint64_t errors = 0;
    double p50 = 0, p99 = 0;  ///< latency of WS frames that arrived in this second
};

struct Report {
    Options options;
    std::string serverInfo;  ///< GET /api/v1/info's gl_renderer and device, when reachable
    double windowS = 0;
    std::vector<WorkerResult> workers;
    std::vector<TimelinePoint> timeline;
    // Aggregates over the window.
    Percentiles wsLatency, restLatency;
    Percentiles firstFrame;  ///< the sessions' firstFrameMs (those that got a frame)
    PathSplit split;         ///< from the frame headers (servers that send version 3)
    std::uint64_t wsFrames = 0, wsBytes = 0, restOk = 0, restBytes = 0, restBusy = 0;
    std::uint64_t errors = 0, inputsSent = 0, inputsEchoed = 0;
    std::int64_t serverDroppedStats = 0;     ///< sum of the sessions' stats replies
    std::int64_t serverDroppedMetrics = -1;  ///< bodhi_frames_dropped_total delta; -1 unreadable
    double minSessionFps = 0, meanSessionFps = 0, maxSessionFps = 0;
    std::map<int, std::uint64_t> restStatus;  ///< HTTP status -> count (0: transport error)
    std::vector<std::string> failures;        ///< threshold failures, empty = pass
    /// From the server's /metrics before and after the run (-1: unreadable): its process CPU
    /// (all threads), the H.264 encoders' wall time and units, and how many streams switched
    /// to or from their economy settings (the encode threads behind).
    double serverCpuS = -1, videoEncodeS = -1;
    std::int64_t videoUnits = -1, videoEconomySwitches = -1;
    bool nothingWorked = false;               ///< no frame and no 200 at all
};

/// The split over every worker's PathSamples whose spans are all known.
PathSplit pathSplit(const std::vector<WorkerResult>& workers);

/// One flag of `bodhi loadtest` (app/LoadtestCommand.cpp makes the command line of them): its
/// value's name ("" for a switch), its help, and the setter onto the Options (false: refused).
struct LoadtestFlag {
    std::string flag, metavar, help;
    std::function<bool(const std::string&)> set;
};
/// The flags, setting `o` (which must outlive them).
std::vector<LoadtestFlag> loadtestFlags(Options& o);
/// After the flags: something to run, the size and --desc valid as the server would find them,
/// the URL well formed. False with `error`.
bool checkLoadtestOptions(const Options& o, std::string& error);
/// Loopback, or a host listed in allowHosts: the only targets a run may have. Sets `error`.
bool hostAllowed(const Options& o, std::string& error);

/// Runs the load and returns the figures; throws std::runtime_error on a refused host or URL.
/// Takes at most ramp + warm-up + duration + a few seconds of grace, whatever the server does.
Report run(const Options& o);

void printTable(std::ostream& os, const Report& r);
nlohmann::json toJson(const Report& r);
void writeCsv(std::ostream& os, const Report& r);

/// `bodhi loadtest` once its flags are parsed: 0 when every asked threshold holds, 1 when one
/// fails, 2 on a refused host, 3 when nothing worked (no frame, no successful request).
int runLoadtest(const Options& o);

}  // namespace bodhi::loadtest
