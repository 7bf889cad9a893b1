#include "server/ServerConfig.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "codec/Video.h"
#include "core/AutoQualityTable.h"
#include "core/Paths.h"
#include "server/Log.h"

#ifndef BODHI_DEFAULT_WEB_ROOT
#define BODHI_DEFAULT_WEB_ROOT "web-client/dist"
#endif

namespace bodhi::server {
namespace {

bool toInt(std::string_view s, int lo, int hi, int& out) {
    int v = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size() || v < lo || v > hi) return false;
    out = v;
    return true;
}

bool toDouble(std::string_view s, double lo, double hi, double& out) {
    try {
        std::size_t used = 0;
        const double v = std::stod(std::string(s), &used);
        if (used != s.size() || !(v >= lo && v <= hi)) return false;
        out = v;
        return true;
    } catch (const std::exception&) {
        return false;
    }
}

using Option = ServeOption;

/// What the listener can bind without a resolver: an IP literal ("[::1]" too) or localhost.
bool isListenHost(std::string_view host) {
    if (host == "localhost") return true;
    std::string h(host);
    if (h.size() > 2 && h.front() == '[' && h.back() == ']') h = h.substr(1, h.size() - 2);
    in_addr v4{};
    in6_addr v6{};
    return ::inet_pton(AF_INET, h.c_str(), &v4) == 1 || ::inet_pton(AF_INET6, h.c_str(), &v6) == 1;
}

/// A refused value's reason, for the message (ServeOption::set).
[[noreturn]] void refuseValue(const std::string& why) {
    throw std::invalid_argument(why);
}

template <class T>
[[noreturn]] void outOfRange(T lo, T hi) {
    std::ostringstream os;
    os << "must be a number from " << lo << " to " << hi;
    refuseValue(os.str());
}

// How --help shows a default: numbers as a person would type them (10, 0.5, 1e+12).
template <class T>
std::string shown(T v) {
    std::ostringstream os;
    os << v;
    return os.str();
}

template <class T>
ServeSetter::Show showMember(T ServerConfig::*m) {
    return [m](const ServerConfig& c) { return shown(c.*m); };
}

ServeSetter intField(int ServerConfig::*m, int lo, int hi) {
    return {[=](ServerConfig& c, std::string_view v) {
                if (!toInt(v, lo, hi, c.*m)) outOfRange(lo, hi);
                return true;
            },
            showMember(m)};
}

ServeSetter sizeField(std::size_t ServerConfig::*m, int lo, int hi) {
    return {[=](ServerConfig& c, std::string_view v) {
                int i = 0;
                if (!toInt(v, lo, hi, i)) outOfRange(lo, hi);
                c.*m = static_cast<std::size_t>(i);
                return true;
            },
            showMember(m)};
}

ServeSetter stringField(std::string ServerConfig::*m) {
    return {[=](ServerConfig& c, std::string_view v) {
                if (v.empty()) return false;
                c.*m = std::string(v);
                return true;
            },
            showMember(m)};
}

ServeSetter doubleField(double ServerConfig::*m, double lo, double hi) {
    return {[=](ServerConfig& c, std::string_view v) {
                if (!toDouble(v, lo, hi, c.*m)) outOfRange(lo, hi);
                return true;
            },
            showMember(m)};
}

ServeSetter boolField(bool ServerConfig::*m) {
    return {[=](ServerConfig& c, std::string_view v) {
                const bool on = v == "1" || v == "true" || v == "yes";
                const bool off = v == "0" || v == "false" || v == "no";
                if (on || off) c.*m = on;
                return on || off;
            },
            [m](const ServerConfig& c) { return std::string(c.*m ? "1" : "0"); }};
}

/// Comma-separated; repeating the flag adds more.
std::function<bool(ServerConfig&, std::string_view)> listField(
    std::vector<std::string> ServerConfig::*m) {
    return [=](ServerConfig& c, std::string_view v) {
        while (!v.empty()) {
            const auto comma = v.find(',');
            std::string_view item = v.substr(0, comma);
            v = comma == std::string_view::npos ? std::string_view{} : v.substr(comma + 1);
            while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
            while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
            if (item.empty()) return false;
            (c.*m).emplace_back(item);
        }
        return true;
    };
}

// --max-triangles etc.: one flag per core::kSceneLimitFields entry, env BODHI_MAX_TRIANGLES.
void addSceneLimitOptions(std::vector<Option>& out) {
    static std::deque<std::string> text;  // the string_views below point here
    for (const auto& f : core::kSceneLimitFields) {
        std::string env = "BODHI_" + std::string(f.flag.substr(2));
        for (char& c : env) c = c == '-' ? '_' : static_cast<char>(std::toupper(c));
        text.push_back(env);
        std::string_view envView = text.back();
        out.push_back({f.flag,
                       envView,
                       f.help,
                       {[&f](ServerConfig& c, std::string_view v) {
                            return core::setSceneLimit(c.sceneLimits, f, v);
                        },
                        [&f](const ServerConfig& c) { return shown(c.sceneLimits.*f.member); }}});
    }
}

}  // namespace

const std::vector<ServeOption>& serveOptions() {
    static const std::vector<Option> kOptions = [] {
        std::vector<Option> o = {
            {"--host",
             "BODHI_HOST",
             "address to listen on: an IP address or localhost",
             {[](ServerConfig& c, std::string_view v) {
                  if (!isListenHost(v)) return false;
                  c.host = std::string(v);
                  return true;
              },
              [](const ServerConfig& c) { return shown(c.host); }}},
            {"--port", "BODHI_PORT", "HTTP + WebSocket port, 0 = any",
             intField(&ServerConfig::port, 0, 65535)},
            {"--ws-port", "BODHI_WS_PORT", "extra WebSocket port; 0 = same as --port",
             intField(&ServerConfig::wsPort, 0, 65535)},
            {"--gpu", "BODHI_GPU", "EGL device index; -1 = first hardware device, else software",
             intField(&ServerConfig::gpu, -1, 1024)},
            {"--scene", "BODHI_SCENE", "scene to load", stringField(&ServerConfig::scene)},
            {"--max-sessions", "BODHI_MAX_SESSIONS", "concurrent sessions",
             intField(&ServerConfig::maxSessions, 1, 100000)},
            {"--max-size", "BODHI_MAX_SIZE", "largest image side a client may ask for",
             intField(&ServerConfig::maxSize, 16, 8192)},
            {"--max-body", "BODHI_MAX_BODY", "request body / WebSocket message bytes",
             sizeField(&ServerConfig::maxBodyBytes, 1024, 64 << 20)},
            {"--data-dir", "BODHI_DATA_DIR",
             "data folder: assets/, web/, auto_default.json (<exe>/../share/bodhi if there)",
             stringField(&ServerConfig::dataDir)},
            {"--web-root", "BODHI_WEB_ROOT", "web client directory (compiled-in web-client/dist)",
             stringField(&ServerConfig::webRoot)},
            {"--auto-quality", "BODHI_AUTO_QUALITY",
             "quality=auto table (compiled-in accuracy/auto_default.json)",
             stringField(&ServerConfig::autoQualityFile)},
            {"--io-threads", "BODHI_IO_THREADS", "network threads",
             intField(&ServerConfig::ioThreads, 1, 64)},
            {"--encode-threads", "BODHI_ENCODE_THREADS",
             "CPU image encoder threads, 0 = hardware threads less render and I/O",
             intField(&ServerConfig::encodeThreads, 0, 256)},
            {"--encoder",
             "BODHI_ENCODER",
             "JPEG encoder: auto (GPU if the renderer has one) or cpu",
             {[](ServerConfig& c, std::string_view v) {
                  if (v != "auto" && v != "cpu") return false;
                  c.gpuJpeg = v == "auto";
                  return true;
              },
              [](const ServerConfig& c) { return std::string(c.gpuJpeg ? "auto" : "cpu"); }}},
            {"--video-encoder",
             "BODHI_VIDEO_ENCODER",
             "H.264 encoder: auto (NVENC where the GPU has one, else libx264) or cpu (libx264)",
             {[](ServerConfig& c, std::string_view v) {
                  if (v != "auto" && v != "cpu") return false;
                  c.video.allowHardware = v == "auto";
                  return true;
              },
              [](const ServerConfig& c) {
                  return std::string(c.video.allowHardware ? "auto" : "cpu");
              }}},
            {"--video-preset",
             "BODHI_VIDEO_PRESET",
             "libx264 speed preset: ultrafast, superfast, veryfast, faster, fast, medium",
             {[](ServerConfig& c, std::string_view v) {
                  for (const char* p :
                       {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium"})
                      if (v == p) {
                          c.video.preset = std::string(v);
                          return true;
                      }
                  return false;
              },
              [](const ServerConfig& c) { return c.video.preset; }}},
            {"--video-x264-params",
             "BODHI_VIDEO_X264_PARAMS",
             "libx264 options after the preset, as x264's key=value:key=value, checked at "
             "start-up (e.g. cabac=0: less CPU a frame, a few % more bits at the quality)",
             {[](ServerConfig& c, std::string_view v) {
                  c.video.x264Params = std::string(v);
                  return true;
              },
              [](const ServerConfig& c) { return c.video.x264Params; }}},
            {"--video-economy-params",
             "BODHI_VIDEO_ECONOMY_PARAMS",
             "libx264 options a stream switches to while the encode threads cannot keep up "
             "(after --video-x264-params; each stream re-opens at an IDR, one at a time) and "
             "back from once they catch up; none: never",
             {[](ServerConfig& c, std::string_view v) {
                  c.video.economyParams = v == "none" ? std::string() : std::string(v);
                  return true;
              },
              [](const ServerConfig& c) {
                  return c.video.economyParams.empty() ? std::string("none")
                                                       : c.video.economyParams;
              }}},
            {"--video-threads",
             "BODHI_VIDEO_THREADS",
             "libx264 slice threads per stream",
             {[](ServerConfig& c, std::string_view v) { return toInt(v, 1, 16, c.video.threads); },
              [](const ServerConfig& c) { return shown(c.video.threads); }}},
            {"--video-crf",
             "BODHI_VIDEO_CRF",
             "libx264 constant quality under the session's bitrate cap, lower = better",
             {[](ServerConfig& c, std::string_view v) { return toInt(v, 10, 40, c.video.crf); },
              [](const ServerConfig& c) { return shown(c.video.crf); }}},
            {"--pass-timing-every", "BODHI_PASS_TIMING_EVERY",
             "time every GPU pass of one session frame in N (per-pass metrics); the others "
             "time the frame only, ~5 % more frames/s",
             intField(&ServerConfig::passTimingEvery, 1, 1000000)},
            {"--cache-frames", "BODHI_CACHE_FRAMES", "encoded REST frames kept for reuse",
             intField(&ServerConfig::cacheFrames, 0, 100000)},
            {"--session-idle",
             "BODHI_SESSION_IDLE",
             "seconds before an unwatched session expires",
             {[](ServerConfig& c, std::string_view v) {
                  return toDouble(v, 1.0, 1e7, c.sessionIdleS);
              },
              [](const ServerConfig& c) { return shown(c.sessionIdleS); }}},
            {"--session-prefix", "BODHI_SESSION_PREFIX",
             "backend tag for session ids, <tag>-<hex> (none)",
             [](ServerConfig& c, std::string_view v) {
                 const bool ok = !v.empty() && v.size() <= 32 &&
                                 v.find_first_not_of(
                                     "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                     "0123456789_") == std::string_view::npos;
                 if (ok) c.sessionPrefix = std::string(v);
                 return ok;
             }},
            {"--scenes", "BODHI_SCENES", "folder whose .gltf/.glb files are served by name (none)",
             stringField(&ServerConfig::scenesDir)},
            {"--scene-cache-bytes",
             "BODHI_SCENE_CACHE_BYTES",
             "memory for parsed scenes, and for scenes on the GPU",
             {[](ServerConfig& c, std::string_view v) {
                  std::uint64_t x = 0;
                  auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
                  if (ec != std::errc() || p != v.data() + v.size())
                      refuseValue("must be a number of bytes");
                  if (x < kMinSceneCacheBytes)
                      refuseValue("must be at least " + std::to_string(kMinSceneCacheBytes) +
                                  " (1 MiB)");
                  c.sceneCacheBytes = x;
                  return true;
              },
              [](const ServerConfig& c) { return shown(c.sceneCacheBytes); }}},
            {"--token-file", "BODHI_TOKEN_FILE",
             "bearer tokens, one a line; none: no auth, loopback only",
             stringField(&ServerConfig::tokenFile)},
            {"--insecure-no-auth", "BODHI_INSECURE_NO_AUTH",
             "allow a non-loopback --host without tokens (switch)",
             [](ServerConfig& c, std::string_view v) {
                 c.insecureNoAuth = v != "0";
                 return true;
             },
             false},
            {"--public-health", "BODHI_PUBLIC_HEALTH", "/api/v1/health without a token, 0|1",
             boolField(&ServerConfig::publicHealth)},
            {"--public-metrics", "BODHI_PUBLIC_METRICS", "/metrics without a token, 0|1",
             boolField(&ServerConfig::publicMetrics)},
            {"--allow-origin", "BODHI_ALLOW_ORIGIN",
             "extra allowed Origins, comma-separated, * = any (same origin only)",
             listField(&ServerConfig::allowOrigins)},
            {"--allow-host", "BODHI_ALLOW_HOST",
             "extra Host names accepted on loopback, comma-separated (none)",
             listField(&ServerConfig::allowHosts)},
            {"--max-connections", "BODHI_MAX_CONNECTIONS", "open connections, all clients",
             intField(&ServerConfig::maxConnections, 1, 1000000)},
            {"--max-connections-per-client", "BODHI_MAX_CONNECTIONS_PER_CLIENT",
             "open connections per client address",
             intField(&ServerConfig::maxConnectionsPerClient, 1, 1000000)},
            {"--header-timeout", "BODHI_HEADER_TIMEOUT", "seconds for a request's headers",
             doubleField(&ServerConfig::headerTimeoutS, 0.1, 3600)},
            {"--idle-timeout", "BODHI_IDLE_TIMEOUT", "seconds a keep-alive connection may idle",
             doubleField(&ServerConfig::idleTimeoutS, 0.1, 3600)},
            {"--max-input-rate", "BODHI_MAX_INPUT_RATE", "WebSocket messages per second per socket",
             intField(&ServerConfig::maxInputRate, 1, 100000)},
            {"--max-sessions-per-token", "BODHI_MAX_SESSIONS_PER_TOKEN",
             "sessions one token may hold",
             intField(&ServerConfig::maxSessionsPerToken, 1, 100000)},
            {"--max-render-ms", "BODHI_MAX_RENDER_MS",
             "milliseconds one frame may take here, render and encode, as predicted from the "
             "frames measured",
             doubleField(&ServerConfig::maxRenderMs, 1, 1e7)},
            {"--max-bytes-in-flight", "BODHI_MAX_BYTES_IN_FLIGHT",
             "a socket's unsent + unacknowledged bytes before its frames pause",
             sizeField(&ServerConfig::maxBytesInFlight, 16 * 1024, 1 << 30)},
            {"--log-level",
             "BODHI_LOG_LEVEL",
             "debug|info|warn|error|off; info logs every request and WebSocket session",
             {[](ServerConfig& c, std::string_view v) {
                  log::Level l;
                  if (!log::parseLevel(v, l)) return false;
                  c.logLevel = std::string(v);
                  return true;
              },
              [](const ServerConfig& c) { return c.logLevel; }}},
            {"--log-format",
             "BODHI_LOG_FORMAT",
             "log lines as text or json",
             {[](ServerConfig& c, std::string_view v) {
                  log::Format f;
                  if (!log::parseFormat(v, f)) return false;
                  c.logFormat = std::string(v);
                  return true;
              },
              [](const ServerConfig& c) { return c.logFormat; }}},
            {"--drain-seconds", "BODHI_DRAIN_SECONDS", "SIGTERM: seconds to finish queued work",
             doubleField(&ServerConfig::drainSeconds, 0, 3600)},
        };
        addSceneLimitOptions(o);
        return o;
    }();
    return kOptions;
}

std::string defaultWebRoot(std::string_view dataDir) {
    return core::dataPath(dataDir, "web", BODHI_DEFAULT_WEB_ROOT);
}

std::vector<std::string> loadTokens(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot read token file '" + path + "'");
    std::vector<std::string> out;
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        const auto b = line.find_first_not_of(" \t\r");
        if (b == std::string::npos || line[b] == '#') continue;
        const auto e = line.find_last_not_of(" \t\r");
        std::string t = line.substr(b, e - b + 1);
        // The token travels in a WebSocket subprotocol, which must be an HTTP token.
        const bool charsOk = t.find_first_not_of(
                                 "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuv"
                                 "wxyz0123456789._~+-") == std::string::npos;
        if (t.size() < 16 || !charsOk)
            throw std::runtime_error("token file '" + path + "' line " + std::to_string(lineNo) +
                                     ": a token needs 16 or more of [A-Za-z0-9._~+-]");
        out.push_back(std::move(t));
    }
    if (out.empty()) throw std::runtime_error("token file '" + path + "' holds no token");
    return out;
}

bool isLoopbackHost(std::string_view host) {
    std::string h(host);
    for (auto& c : h) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (h == "localhost") return true;
    // Only a literal counts: "127.attacker.example" begins like one and resolves anywhere.
    in_addr v4{};
    if (::inet_pton(AF_INET, h.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
    if (h.size() > 2 && h.front() == '[' && h.back() == ']') h = h.substr(1, h.size() - 2);
    in6_addr v6{};
    return ::inet_pton(AF_INET6, h.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

std::string fitToDescriptors(ServerConfig& c, std::uint64_t descriptorLimit) {
    auto u = [](int v) { return static_cast<std::uint64_t>(v); };
    const std::uint64_t needed = u(c.maxConnections) + u(c.probationConnections) +
                                 u(c.refusalWaits) + u(c.monitorConnections) + 1 +
                                 kDescriptorReserve;
    if (descriptorLimit >= needed) return {};
    const std::int64_t room = std::max<std::int64_t>(
        4, static_cast<std::int64_t>(descriptorLimit) - kDescriptorReserve - 1);
    auto share = [&](int wanted, std::int64_t part) {
        return static_cast<int>(std::clamp<std::int64_t>(part, 1, std::max(wanted, 1)));
    };
    const int probation = share(c.probationConnections, room / 8);
    const int waits = share(c.refusalWaits, room / 8);
    const int monitor = share(c.monitorConnections, room / 16);
    const int regular = share(c.maxConnections, room - probation - waits - monitor);
    std::string line =
        "descriptor limit " + std::to_string(descriptorLimit) + " (RLIMIT_NOFILE) < " +
        std::to_string(needed) + " needed: connections " + std::to_string(c.maxConnections) +
        " -> " + std::to_string(regular) + ", over-limit health checks " +
        std::to_string(c.probationConnections) + " -> " + std::to_string(probation) +
        ", refusal waits " + std::to_string(c.refusalWaits) + " -> " + std::to_string(waits) +
        ", monitoring " + std::to_string(c.monitorConnections) + " -> " + std::to_string(monitor);
    c.maxConnections = regular;
    c.probationConnections = probation;
    c.refusalWaits = waits;
    c.monitorConnections = monitor;
    if (c.maxConnectionsPerClient > regular) {
        line += ", per client " + std::to_string(c.maxConnectionsPerClient) + " -> " +
                std::to_string(regular);
        c.maxConnectionsPerClient = regular;
    }
    return line + " (raise `ulimit -n` for more)";
}

bool finishServeConfig(ServerConfig& config, std::string& error) {
    // The renderer's assets come from the same folder (RendererOptions::dataDir).
    const std::string data = core::dataDir(config.dataDir);
    if (config.webRoot.empty()) config.webRoot = defaultWebRoot(data);
    if (config.autoQualityFile.empty())
        config.autoQualityFile = core::defaultAutoQualityPath(data);
    // Checked here, with the preset whichever flag came first: libx264 takes an option it
    // does not know with only a warning, which no stream would report.
    if (!config.video.x264Params.empty()) {
        const std::string why =
            codec::video::x264OptionsError(config.video.preset, config.video.x264Params);
        if (!why.empty()) {
            error = "--video-x264-params '" + config.video.x264Params + "': " + why;
            return false;
        }
    }
    if (!config.video.economyParams.empty()) {
        const std::string why =
            codec::video::x264OptionsError(config.video.preset, x264ParamsBehind(config.video));
        if (!why.empty()) {
            error = "--video-economy-params '" + config.video.economyParams + "': " + why;
            return false;
        }
    }
    if (!config.tokenFile.empty()) {
        try {
            config.tokens = loadTokens(config.tokenFile);
        } catch (const std::exception& e) {
            error = e.what();
            return false;
        }
    }
    return true;
}

std::string x264ParamsBehind(const VideoSettings& v) {
    if (v.x264Params.empty() || v.economyParams.empty()) return v.x264Params + v.economyParams;
    return v.x264Params + ":" + v.economyParams;
}

void printConfig(std::ostream& os, const ServerConfig& c) {
    os << "  host " << c.host << "  port " << c.port << "  ws-port "
       << (c.wsPort ? std::to_string(c.wsPort) : std::string("(same)")) << "\n"
       << "  gpu " << c.gpu << "  scene " << c.scene << "\n"
       << "  max-sessions " << c.maxSessions << "  max-size " << c.maxSize << "  max-body "
       << c.maxBodyBytes << "\n"
       << "  io-threads " << c.ioThreads << "  encode-threads "
       << (c.encodeThreads ? std::to_string(c.encodeThreads) : std::string("auto")) << "  encoder "
       << (c.gpuJpeg ? "auto" : "cpu") << "  video " << (c.video.allowHardware ? "auto" : "cpu")
       << " " << c.video.preset << (c.video.x264Params.empty() ? "" : " " + c.video.x264Params)
       << " crf " << c.video.crf << " x" << c.video.threads << " economy "
       << (c.video.economyParams.empty() ? std::string("none") : c.video.economyParams)
       << "  pass-timing-every " << c.passTimingEvery
       << "  cache-frames " << c.cacheFrames << "  session-idle "
       << c.sessionIdleS << "s\n"
       << "  web-root " << c.webRoot << "\n"
       << "  auto-quality " << c.autoQualityFile << "\n";
    if (!c.scenesDir.empty()) os << "  scenes " << c.scenesDir << "\n";
    if (!c.sessionPrefix.empty()) os << "  session-prefix " << c.sessionPrefix << "\n";
    // Never the tokens themselves: only how many.
    if (c.tokens.empty())
        os << "  auth: none" << (c.insecureNoAuth ? " (--insecure-no-auth)" : ", loopback only")
           << "\n";
    else
        os << "  auth: " << c.tokens.size() << " bearer token(s) from " << c.tokenFile
           << "; public: " << (c.publicHealth ? "health " : "")
           << (c.publicMetrics ? "metrics" : "") << "\n";
    os << "  origins: same origin";
    for (const auto& o : c.allowOrigins) os << ", " << o;
    os << "\n  limits: connections " << c.maxConnections << " (" << c.maxConnectionsPerClient
       << " per client, " << c.probationConnections << " more for health checks, " << c.refusalWaits
       << " refusal waits, " << c.monitorConnections << " for monitoring)  input " << c.maxInputRate
       << "/s  sessions/token " << c.maxSessionsPerToken << "  render ms " << c.maxRenderMs
       << "  bytes in flight " << c.maxBytesInFlight << "  drain " << c.drainSeconds << "s\n";
}

}  // namespace bodhi::server
