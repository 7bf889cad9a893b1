#pragma once
// Process-wide settings of `bodhi serve`: defaults here, overridden by BODHI_* environment
// variables, overridden in turn by command-line flags. Printed at start-up.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/SceneLimits.h"

namespace bodhi::server {

/// How sessions that stream H.264 are coded (codec/Video.h).
struct VideoSettings {
    std::string preset = "superfast";  ///< libx264 speed preset
    int threads = 4;                   ///< libx264 slice threads per stream
    int crf = 20;                      ///< libx264 constant quality under the bitrate cap
    bool allowHardware = true;         ///< NVENC where the GPU has a video encoder
    /// libx264 options after the preset, x264's "key=value:key=value" ("": the preset's own)
    std::string x264Params;
    /// More libx264 options a stream codes with while the encode threads cannot keep up
    /// (EncoderLoad), after x264Params; "" never. CAVLC without the 8x8 transform: 17 % less
    /// CPU a frame for 0.002 SSIM at the same bitrate (docs/benchmarks.md).
    std::string economyParams = "cabac=0:8x8dct=0";
};

/// x264Params with economyParams after them: what a stream codes with while the encoders are
/// behind.
std::string x264ParamsBehind(const VideoSettings& v);

/// The smallest --scene-cache-bytes: one small scene must fit.
inline constexpr std::uint64_t kMinSceneCacheBytes = 1ull << 20;

struct ServerConfig {
    std::string host = "127.0.0.1";
    int port = 8080;  ///< 0 = any free port (tests)
    int wsPort = 0;   ///< 0 = WebSocket on `port` too; else an extra listener for it
    int gpu = -1;     ///< EGL device index for the renderer; -1: first hardware, else software
    std::string scene = "default";
    std::string scenesDir;              ///< every .gltf/.glb here is served by its file stem
    core::SceneLimits sceneLimits;  ///< what a scene file may cost (--max-triangles ...)
    std::uint64_t sceneCacheBytes = 2ull << 30;  ///< at least kMinSceneCacheBytes
    int maxSessions = 16;
    int maxSize = 4096;  ///< largest width or height a client may ask for (413 beyond)
    std::size_t maxBodyBytes = 64 * 1024;  ///< HTTP request body and WebSocket message limit
    /// Data folder (core/Paths.h): where the defaults of the next two and the assets come
    /// from; empty = $BODHI_DATA_DIR, else <exe>/../share/bodhi when installed, else the
    /// build-tree paths. core::dataDir(dataDir) is the folder they are read from.
    std::string dataDir;
    std::string webRoot;  ///< static web-client files; empty = <data>/web
    /// quality=auto table (`bodhi quality`'s auto_<scene>.json); empty = the compiled-in
    /// accuracy/auto_default.json. A missing file only disables quality=auto (503).
    std::string autoQualityFile;
    int ioThreads = 2;
    /// 0: defaultEncodeThreads(ioThreads), the hardware threads less the render and I/O threads.
    int encodeThreads = 0;
    /// JPEG encoder for the final stage: true = the renderer's GPU encoder where it has one
    /// (TurboJPEG otherwise, automatically), false = always TurboJPEG ("--encoder cpu").
    bool gpuJpeg = true;
    VideoSettings video;
    /// Session frames whose every pass is timed: one in this many (FrameDesc::timePasses); the
    /// others time the whole frame only. REST renders always time every pass.
    int passTimingEvery = 8;
    int cacheFrames = 64;  ///< LRU of encoded REST frames
    std::size_t cacheBytes = 64u << 20;
    double sessionIdleS = 600.0;  ///< REST-created sessions nobody watches or touches expire
    int maxRenderQueue = 64;      ///< stateless renders waiting for the GPU (503 beyond)
    /// Session ids become "<prefix>-<hex>" so a load balancer can route a session to the backend
    /// that holds it by its id alone (deploy/nginx). [A-Za-z0-9_]{1,32}; empty: bare hex ids.
    std::string sessionPrefix;
    /// Log level (debug|info|warn|error|off; info writes one access-log line per request and
    /// per WebSocket session) and line format (text|json), server/Log.h.
    std::string logLevel = "info";
    std::string logFormat = "text";

    // --- Access (server/Access.h) ---
    std::string tokenFile;            ///< bearer tokens, one a line; empty: no auth (loopback only)
    std::vector<std::string> tokens;  ///< read from tokenFile by finishServeConfig / loadTokens
    bool insecureNoAuth = false;      ///< allow a non-loopback --host without tokens
    bool publicHealth = true;         ///< GET /api/v1/health without a token
    bool publicMetrics = false;       ///< GET /metrics without a token
    /// Origins (scheme://host[:port]) allowed besides the page's own; "*" allows any.
    std::vector<std::string> allowOrigins;
    /// Host header names accepted when bound to loopback, besides localhost/127.0.0.1/[::1].
    std::vector<std::string> allowHosts;

    // --- Limits: each defined here once; /api/v1/info and PROTOCOL.md report them ---
    int maxConnections = 2048;         ///< open TCP connections (HTTP + WebSocket), all clients
    int maxConnectionsPerClient = 64;  ///< per client address
    /// Connections over a limit that may still send one health check (ConnectionTracker.h).
    int probationConnections = 1024;
    /// Connections over every limit waiting (kRefusalWaitMs) for their first bytes, at once.
    int refusalWaits = 256;
    /// Of those, ones asking for health or metrics that are answered by the API as usual.
    int monitorConnections = 16;
    double headerTimeoutS = 10.0;  ///< a request's headers must arrive within this
    double idleTimeoutS = 30.0;    ///< keep-alive connections idle longer are closed
    /// WebSocket client messages applied per second per socket (more are coalesced); a socket
    /// reads kInputReadFactor times this at most, then stops reading until its allowance refills.
    int maxInputRate = 120;
    int maxSessionsPerToken = 8;  ///< when tokens are configured
    /// Milliseconds one frame may take on this device, render and encode, as the cost model
    /// predicts it (server/RenderCost.h): a REST render, session or patch predicted over it is
    /// refused (413 too_costly, the prediction and the budget in the message).
    double maxRenderMs = 60000.0;
    std::size_t maxBytesInFlight = 1u << 20;  ///< a socket's unsent + unacknowledged bytes
    double drainSeconds = 10.0;  ///< SIGTERM: time to finish queued work before exiting
};

/// A WebSocket reads at most this many times --max-input-rate messages a second (a burst of one
/// second's worth), a message costing one unit per kInputReadUnitBytes (at least one). Once the
/// allowance is spent the socket issues no read until it refills: the kernel's receive buffer
/// fills, TCP's window closes and the sender blocks, so a flood costs the I/O threads what this
/// many messages cost, not what the client sends. Within it, messages over --max-input-rate are
/// coalesced (the newest of each type wins), so a client a little over the rate loses no
/// latency to the pause.
inline constexpr int kInputReadFactor = 8;
inline constexpr std::size_t kInputReadUnitBytes = 4096;

/// How long a connection over every limit may wait for its first bytes (ConnectionTracker.h).
inline constexpr int kRefusalWaitMs = 250;
/// Descriptors kept for everything but connections: the log, the listeners, epoll and event
/// fds, the GPU driver, scene files being read, the encoder threads' pipes.
inline constexpr int kDescriptorReserve = 64;
/// Fits the connection limits to a process's descriptor limit (RLIMIT_NOFILE): every connection
/// holds one descriptor (regular, probation, refusal wait and monitoring slot alike), and one
/// more is needed to accept and refuse. When they do not all fit, probation and the refusal
/// waits keep an eighth of what is left each, monitoring a sixteenth, regular connections the
/// rest (at least one each). Returns the start-up line that says what was fitted, or "" when
/// nothing changed.
std::string fitToDescriptors(ServerConfig& config, std::uint64_t descriptorLimit);

/// Reads bearer tokens: one a line, blank lines and lines starting with '#' skipped, surrounding
/// white space trimmed. Throws std::runtime_error (without the token text) on a missing file,
/// no tokens, or a token shorter than 16 characters or outside [A-Za-z0-9._~+-].
std::vector<std::string> loadTokens(const std::string& path);
/// True for "localhost" and for an IP literal in 127.0.0.0/8 or ::1 ("[::1]" too); a name
/// that merely begins with "127." is not one.
bool isLoopbackHost(std::string_view host);

/// The setter of a ServeOption: false, or std::invalid_argument with the reason ("must be at
/// least ..."): refused. `show`, where set, writes the setting of a config as the flag would take
/// it ("" for none), so --help shows the default from ServerConfig{} rather than a copy of it.
struct ServeSetter : std::function<bool(ServerConfig&, std::string_view)> {
    using Set = std::function<bool(ServerConfig&, std::string_view)>;
    using Show = std::function<std::string(const ServerConfig&)>;
    template <class F>
    requires(!std::is_same_v<std::decay_t<F>, ServeSetter>) ServeSetter(F set)
        : Set(std::move(set)) {}
    ServeSetter(Set set, Show s) : Set(std::move(set)), show(std::move(s)) {}
    Show show;
};

/// One setting of `bodhi serve`: its flag, the environment variable that also sets it (flags
/// win), its help, and the setter that checks the value. app/ServeCommand.cpp turns the table
/// into the command line.
struct ServeOption {
    std::string_view flag;
    std::string_view env;
    std::string_view help;
    ServeSetter set;
    bool takesValue = true;  ///< false: a switch (`--insecure-no-auth`; env "1" turns it on)
};
const std::vector<ServeOption>& serveOptions();
/// After the options: the defaults that depend on the build (web root, quality=auto table) and
/// the tokens read from tokenFile. False with `error` on a bad token file.
bool finishServeConfig(ServerConfig& config, std::string& error);
void printConfig(std::ostream& os, const ServerConfig& config);
/// The web client's files: `dataDir`/web for a data folder (core::dataDir), else the
/// directory compiled in as the web client's build output.
std::string defaultWebRoot(std::string_view dataDir);

}  // namespace bodhi::server
