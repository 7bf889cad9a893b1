// Flags, the target check, the figures and their output (table, JSON, CSV) of `bodhi loadtest`.
#include "loadtest/Loadtest.h"

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "loadtest/Internal.h"
#include "protocol/Json.h"

namespace bodhi::loadtest {
namespace {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = net::ip::tcp;

bool isLoopback(const std::string& host) {
    if (host == "localhost" || host == "::1") return true;
    beast::error_code ec;
    const auto a = net::ip::make_address(host, ec);
    return !ec && a.is_loopback();
}

bool toDouble(const std::string& s, double lo, double hi, double& out) {
    try {
        std::size_t used = 0;
        const double v = std::stod(s, &used);
        if (used != s.size() || !(v >= lo && v <= hi)) return false;
        out = v;
        return true;
    } catch (const std::exception&) {
        return false;
    }
}

bool toInt(const std::string& s, long lo, long hi, long& out) {
    long v = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size() || v < lo || v > hi) return false;
    out = v;
    return true;
}

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

nlohmann::json percentilesJson(const Percentiles& p) {
    return {{"count", p.count}, {"p50", p.p50}, {"p95", p.p95},
            {"p99", p.p99},     {"max", p.max}, {"mean", p.mean}};
}

/// The value of the sample `name` (the whole series name, labels included) in Prometheus text;
/// -1 when absent.
double metricValue(const std::string& text, const std::string& name) {
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line))
        if (line.size() > name.size() && line.starts_with(name) && line[name.size()] == ' ') {
            try {
                return std::stod(line.substr(name.size() + 1));
            } catch (const std::exception&) {
                return -1;
            }
        }
    return -1;
}

/// Sum of the H.264 encoders' series `base` (encoder label libx264 and h264_nvenc); -1 if none.
double videoMetric(const std::string& text, const std::string& base) {
    double sum = -1;
    for (const char* e : {"libx264", "h264_nvenc"}) {
        const double v = metricValue(text, base + "{encoder=\"" + e + "\"}");
        if (v >= 0) sum = std::max(sum, 0.0) + v;
    }
    return sum;
}

std::int64_t droppedFromMetrics(const std::string& text) {
    // Prometheus text: "bodhi_frames_dropped_total 12" on its own line.
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line))
        if (line.starts_with("bodhi_frames_dropped_total ")) {
            try {
                return static_cast<std::int64_t>(std::stod(line.substr(27)));
            } catch (const std::exception&) {
                return -1;
            }
        }
    return -1;
}

}  // namespace

PathSplit pathSplit(const std::vector<WorkerResult>& workers) {
    PathSplit s;
    std::array<std::vector<float>, protocol::kPathMarks> stage;
    std::vector<float> server, client, unaccounted;
    double serverSum = 0, clientSum = 0;
    for (const auto& w : workers)
        for (const auto& p : w.paths) {
            if (p.stageMs.back() < 0) continue;  // its write time never came (the last frame)
            float total = 0;
            for (std::size_t i = 0; i < p.stageMs.size(); ++i) {
                stage[i].push_back(p.stageMs[i]);
                total += p.stageMs[i];
            }
            server.push_back(total);
            client.push_back(p.clientMs);
            unaccounted.push_back(p.clientMs - total);
            serverSum += total;
            clientSum += p.clientMs;
        }
    s.frames = server.size();
    for (std::size_t i = 0; i < stage.size(); ++i) s.stage[i] = percentiles(stage[i]);
    s.server = percentiles(server);
    s.client = percentiles(client);
    s.unaccounted = percentiles(unaccounted);
    s.coverage = clientSum > 0 ? serverSum / clientSum : 0.0;
    return s;
}

Target parseUrl(const std::string& url) {
    constexpr std::string_view kScheme = "http://";
    if (!url.starts_with(kScheme)) throw std::invalid_argument("--url must start with http://");
    std::string rest = url.substr(kScheme.size());
    if (!rest.empty() && rest.back() == '/') rest.pop_back();
    if (rest.find('/') != std::string::npos)
        throw std::invalid_argument("--url takes no path: the API is at /api/v1 of the host");
    Target t{rest, "80"};
    if (rest.starts_with('[')) {
        const auto close = rest.find(']');
        if (close == std::string::npos) throw std::invalid_argument("bad IPv6 host in --url");
        t.host = rest.substr(1, close - 1);
        if (close + 1 < rest.size()) {
            if (rest[close + 1] != ':') throw std::invalid_argument("bad --url");
            t.port = rest.substr(close + 2);
        }
    } else if (const auto colon = rest.rfind(':'); colon != std::string::npos) {
        t.host = rest.substr(0, colon);
        t.port = rest.substr(colon + 1);
    }
    long port = 0;
    if (t.host.empty() || !toInt(t.port, 1, 65535, port))
        throw std::invalid_argument("bad host or port in --url '" + url + "'");
    return t;
}

bool hostAllowed(const Options& o, std::string& error) {
    Target t;
    try {
        t = parseUrl(o.url);
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
    if (isLoopback(t.host)) return true;
    if (std::find(o.allowHosts.begin(), o.allowHosts.end(), t.host) != o.allowHosts.end())
        return true;
    error = "refusing to load-test '" + t.host +
            "': only loopback unless the host is named with --allow-host " + t.host;
    return false;
}

std::string httpGet(const Target& target, const std::string& path) {
    net::io_context ioc;
    beast::tcp_stream stream(ioc);
    tcp::resolver resolver(ioc);
    beast::flat_buffer buf;
    http::request<http::empty_body> req{http::verb::get, path, 11};
    req.set(http::field::host, target.host + ":" + target.port);
    http::response<http::string_body> res;
    bool ok = false;
    resolver.async_resolve(target.host, target.port, [&](beast::error_code ec, auto eps) {
        if (ec) return;
        stream.async_connect(eps, [&](beast::error_code ec2, auto) {
            if (ec2) return;
            http::async_write(stream, req, [&](beast::error_code ec3, std::size_t) {
                if (ec3) return;
                http::async_read(stream, buf, res, [&](beast::error_code ec4, std::size_t) {
                    ok = !ec4 && res.result_int() == 200;
                });
            });
        });
    });
    stream.expires_after(std::chrono::seconds(3));
    ioc.run_for(std::chrono::seconds(4));
    return ok ? res.body() : std::string();
}

Percentiles percentiles(std::vector<float>& v) {
    Percentiles p;
    p.count = v.size();
    if (v.empty()) return p;
    std::sort(v.begin(), v.end());
    auto rank = [&](double q) {
        const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
        return static_cast<double>(v[std::clamp<std::size_t>(i, 1, v.size()) - 1]);
    };
    p.p50 = rank(0.50);
    p.p95 = rank(0.95);
    p.p99 = rank(0.99);
    p.max = v.back();
    double sum = 0;
    for (float x : v) sum += x;
    p.mean = sum / static_cast<double>(v.size());
    return p;
}

std::vector<LoadtestFlag> loadtestFlags(Options& o) {
    auto i32 = [](int& out, long lo, long hi) {
        return [&out, lo, hi](const std::string& v) {
            long n = 0;
            return toInt(v, lo, hi, n) && (out = int(n), true);
        };
    };
    auto real = [](double& out, double lo, double hi) {
        return [&out, lo, hi](const std::string& v) { return toDouble(v, lo, hi, out); };
    };
    auto text = [](std::string& out) {
        return [&out](const std::string& v) {
            out = v;
            return !v.empty();
        };
    };
    const std::string sessions = "WebSocket sessions, 0.." + std::to_string(kMaxSessions) + " (1)";
    const std::string rest =
        "REST POST /api/v1/render workers, 0.." + std::to_string(kMaxRestConcurrency) + " (0)";
    return {
        {"--url", "U", "server, http://host:port (http://127.0.0.1:8080)", text(o.url)},
        {"--allow-host", "H", "allow this non-loopback host (repeatable); others are refused",
         [&o](const std::string& v) {
             o.allowHosts.push_back(v);
             return true;
         }},
        {"--sessions", "N", sessions, i32(o.sessions, 0, kMaxSessions)},
        {"--rate", "HZ", "camera inputs per second per session, <= 240 (30)",
         real(o.inputHz, 0.1, kMaxInputHz)},
        {"--input-hz", "HZ", "the same as --rate", real(o.inputHz, 0.1, kMaxInputHz)},
        {"--open-loop", "",
         "measure every input, as a user dragging feels it: input N's latency is the first "
         "frame echoing a seq >= N (default: only the inputs a frame echoes)",
         [&o](const std::string&) { return o.openLoop = true; }},
        {"--stream-fps", "F", "ask for continuous frames at F; 0 = a frame per input (0)",
         real(o.streamFps, 0, 240)},
        {"--socket-sessions", "",
         "let each socket create its session (starts at the default desc) instead of POST "
         "/api/v1/sessions + join + DELETE",
         [&o](const std::string&) { return o.socketSessions = true; }},
        {"--size", "WxH", "frame size (640x360); the server's ranges apply",
         [&o](const std::string& v) {
             const auto x = v.find('x');
             long w = 0, h = 0;
             // Any positive size parses; checkLoadtestOptions validates it as a FrameDesc.
             if (x == std::string::npos || !toInt(v.substr(0, x), 1, 1L << 30, w) ||
                 !toInt(v.substr(x + 1), 1, 1L << 30, h))
                 return false;
             o.width = int(w);
             o.height = int(h);
             return true;
         }},
        {"--format", "F",
         "the sessions' frame format: jpeg, png or h264 (an H.264 stream: Mbit/s and the "
         "server's encode CPU are reported) (the server's default, jpeg)",
         [&o](const std::string& v) {
             if (v != "jpeg" && v != "png" && v != "h264") return false;
             o.format = v;
             return true;
         }},
        {"--no-adapt", "",
         "ask the server not to adapt the sessions to their links (send every frame as asked)",
         [&o](const std::string&) { return !(o.adapt = false); }},
        {"--desc", "JSON", "extra FrameDesc fields, e.g. '{\"quality\":{\"shadow_map_size\":256}}'",
         [&o](const std::string& v) {
             o.desc = nlohmann::json::parse(v, nullptr, false);
             return o.desc.is_object();
         }},
        {"--orbit-deg-s", "D", "camera orbit speed (45)", real(o.orbitDegPerS, -3600, 3600)},
        {"--rest", "C", rest, i32(o.restConcurrency, 0, kMaxRestConcurrency)},
        {"--duration", "S", "measured seconds, <= 3600 (10)",
         real(o.durationS, 0.1, kMaxDurationS)},
        {"--ramp", "S", "start sessions/workers evenly over S seconds first (0)",
         real(o.rampS, 0, 600)},
        {"--warmup", "S", "unmeasured seconds after the ramp (1)", real(o.warmupS, 0, 60)},
        {"--threads", "T", "client I/O threads (2)", i32(o.threads, 1, kMaxThreads)},
        {"--spin", "",
         "the client's I/O threads poll instead of sleeping, so their own wake-up is not in "
         "the latency they measure (each keeps a core busy)",
         [&o](const std::string&) { return o.spin = true; }},
        {"--min-fps", "F", "fail (exit 1) if any session's frames/s < F (REST only: req/s)",
         real(o.minFps, 0, 1e6)},
        {"--max-p99-ms", "MS", "fail if the aggregate p99 input-to-frame latency > MS",
         real(o.maxP99Ms, 0, 1e7)},
        {"--max-errors", "N", "fail if more than N errors",
         [&o](const std::string& v) { return toInt(v, 0, 1L << 40, o.maxErrors); }},
        {"--json", "FILE", "full report as JSON (tools/plot_loadtest.py draws it as SVG)",
         text(o.jsonPath)},
        {"--csv", "FILE", "one row per session / worker", text(o.csvPath)},
        {"--quiet", "", "no progress lines on stderr",
         [&o](const std::string&) { return !(o.progress = false); }},
    };
}

bool checkLoadtestOptions(const Options& o, std::string& error) {
    if (o.sessions + o.restConcurrency == 0) {
        error = "nothing to run: --sessions and --rest are both 0";
        return false;
    }
    // The same checks the server makes, so a typo fails here rather than as N error replies.
    try {
        core::FrameDesc d;
        nlohmann::json patch = o.desc;
        patch["width"] = o.width;
        patch["height"] = o.height;
        if (!o.format.empty()) patch["format"] = o.format;
        protocol::applyPatch(d, patch);
    } catch (const core::ValidationError& e) {
        error = "--desc: " + e.field + ": " + e.what();
        return false;
    }
    try {
        parseUrl(o.url);
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
    return true;
}

Report run(const Options& o) {
    std::string error;
    if (!hostAllowed(o, error)) throw std::runtime_error(error);
    const Target target = parseUrl(o.url);
    Report r;
    r.options = o;
    const auto info = nlohmann::json::parse(httpGet(target, "/api/v1/info"), nullptr, false);
    if (info.is_object())
        r.serverInfo = info.value("gl_renderer", "?") + " | " + info.value("device", "?") +
                       " | bodhi " + info.value("version", "?");
    const std::string metrics0 = httpGet(target, "/metrics");
    const auto dropped0 = droppedFromMetrics(metrics0);
    const auto t0 = std::chrono::steady_clock::now();

    RawRun raw = runWorkers(o, target);

    const std::string metrics1 = httpGet(target, "/metrics");
    const double wallS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto dropped1 = droppedFromMetrics(metrics1);
    if (dropped0 >= 0 && dropped1 >= dropped0) r.serverDroppedMetrics = dropped1 - dropped0;
    // Server CPU over the whole run (ramp and warm-up too), as cores: CPU seconds / wall seconds.
    const double cpu0 = metricValue(metrics0, "process_cpu_seconds_total"),
                 cpu1 = metricValue(metrics1, "process_cpu_seconds_total");
    if (cpu0 >= 0 && cpu1 >= cpu0 && wallS > 0) r.serverCpuS = (cpu1 - cpu0) / wallS;
    const double enc0 = videoMetric(metrics0, "bodhi_encode_seconds_sum"),
                 enc1 = videoMetric(metrics1, "bodhi_encode_seconds_sum");
    const double units0 = videoMetric(metrics0, "bodhi_encoded_total"),
                 units1 = videoMetric(metrics1, "bodhi_encoded_total");
    if (enc0 >= 0 && enc1 >= enc0 && units1 >= units0) {
        r.videoEncodeS = enc1 - enc0;
        r.videoUnits = std::int64_t(units1 - units0);
    }
    const double sw0 = metricValue(metrics0, "bodhi_video_economy_switches_total"),
                 sw1 = metricValue(metrics1, "bodhi_video_economy_switches_total");
    if (sw0 >= 0 && sw1 >= sw0) r.videoEconomySwitches = std::int64_t(sw1 - sw0);
    r.windowS = o.durationS;
    r.restStatus = raw.restStatus;
    std::vector<float> ws, rest, first;
    double fpsSum = 0;
    int nSessions = 0;
    for (auto& w : raw.workers) {
        w.windowS = r.windowS;
        (w.rest ? rest : ws)
            .insert((w.rest ? rest : ws).end(), w.latencyMs.begin(), w.latencyMs.end());
        w.latency = percentiles(w.latencyMs);
        r.errors += w.errors;
        if (w.rest) {
            r.restOk += w.frames;
            r.restBytes += w.bytes;
            r.restBusy += w.busy;
        } else {
            r.wsFrames += w.frames;
            r.wsBytes += w.bytes;
            r.inputsSent += w.inputsSent;
            r.inputsEchoed += w.inputsEchoed;
            if (w.serverDropped > 0) r.serverDroppedStats += w.serverDropped;
            if (w.firstFrameMs >= 0) first.push_back(static_cast<float>(w.firstFrameMs));
            const double f = w.fps();
            r.minSessionFps = nSessions == 0 ? f : std::min(r.minSessionFps, f);
            r.maxSessionFps = std::max(r.maxSessionFps, f);
            fpsSum += f;
            ++nSessions;
        }
    }
    r.meanSessionFps = nSessions ? fpsSum / nSessions : 0.0;
    r.wsLatency = percentiles(ws);
    r.restLatency = percentiles(rest);
    r.firstFrame = percentiles(first);
    r.workers = std::move(raw.workers);
    r.split = pathSplit(r.workers);

    // Per-second latency for the timeline (WebSocket frames only).
    std::map<int, std::vector<float>> perSecond;
    for (const auto& [t, isRest, ms] : raw.timedSamples)
        if (!isRest) perSecond[static_cast<int>(t)].push_back(ms);
    r.timeline = std::move(raw.timeline);
    for (auto& p : r.timeline) {
        auto it = perSecond.find(static_cast<int>(std::lround(p.t)) - 1);
        if (it == perSecond.end()) continue;
        const auto q = percentiles(it->second);
        p.p50 = q.p50;
        p.p99 = q.p99;
    }

    r.nothingWorked = r.wsFrames == 0 && r.restOk == 0;
    if (raw.hardStopped) r.failures.push_back("some workers did not finish in time (hard stop)");
    if (o.minFps >= 0) {
        if (o.sessions > 0) {
            for (const auto& w : r.workers)
                if (!w.rest && w.fps() < o.minFps)
                    r.failures.push_back("session " + std::to_string(w.index) + " (" +
                                         (w.sessionId.empty() ? "not connected" : w.sessionId) +
                                         "): " + fmt("%.2f", w.fps()) + " frames/s < --min-fps " +
                                         fmt("%g", o.minFps));
        } else if (static_cast<double>(r.restOk) / r.windowS < o.minFps) {
            r.failures.push_back("REST " + fmt("%.2f", static_cast<double>(r.restOk) / r.windowS) +
                                 " req/s < --min-fps " + fmt("%g", o.minFps));
        }
    }
    if (o.maxP99Ms >= 0) {
        auto check = [&](const char* what, const Percentiles& p, bool wanted) {
            if (!wanted) return;
            if (p.count == 0)
                r.failures.push_back(std::string(what) + ": no latency samples for --max-p99-ms");
            else if (p.p99 > o.maxP99Ms)
                r.failures.push_back(std::string(what) + " p99 " + fmt("%.1f", p.p99) +
                                     " ms > --max-p99-ms " + fmt("%g", o.maxP99Ms));
        };
        check("WebSocket", r.wsLatency, o.sessions > 0);
        check("REST", r.restLatency, o.restConcurrency > 0);
    }
    if (o.maxErrors >= 0 && static_cast<long>(r.errors) > o.maxErrors)
        r.failures.push_back(std::to_string(r.errors) + " errors > --max-errors " +
                             std::to_string(o.maxErrors));
    return r;
}

void printTable(std::ostream& os, const Report& r) {
    const auto& o = r.options;
    char line[512];
    os << "bodhi loadtest  " << o.url << "  "
       << (r.serverInfo.empty() ? "(no /api/v1/info)" : r.serverInfo) << "\n";
    std::snprintf(line, sizeof line,
                  "  %d sessions %dx%d, inputs %.4g/s%s%s, REST workers %d, window %.4g s "
                  "(ramp %.4g s, warm-up %.4g s)\n",
                  o.sessions, o.width, o.height, o.inputHz,
                  o.openLoop ? (o.spin ? " open loop, client spinning" : " open loop")
                             : (o.spin ? ", client spinning" : ""),
                  o.streamFps > 0 ? (", stream " + fmt("%g", o.streamFps) + " fps").c_str() : "",
                  o.restConcurrency, r.windowS, o.rampS, o.warmupS);
    os << line;
    if (o.sessions > 0) {
        os << "\n  kind idx session                    frames/s  p50 ms  p95 ms  p99 ms    KB/s"
              "  in/echo   drop  err  last error\n";
        for (const auto& w : r.workers) {
            if (w.rest) continue;
            std::snprintf(
                line, sizeof line,
                "  ws   %3d %-26.26s %8.2f %7.1f %7.1f %7.1f %7.1f %4llu/%-4llu %5lld %4llu  %s\n",
                w.index, w.sessionId.empty() ? "-" : w.sessionId.c_str(), w.fps(), w.latency.p50,
                w.latency.p95, w.latency.p99, w.bytes / r.windowS / 1e3,
                static_cast<unsigned long long>(w.inputsSent),
                static_cast<unsigned long long>(w.inputsEchoed),
                static_cast<long long>(w.serverDropped), static_cast<unsigned long long>(w.errors),
                w.lastError.substr(0, 60).c_str());
            os << line;
        }
    }
    if (o.restConcurrency > 0) {
        os << "\n  kind idx                    req ok/s     p50 ms  p95 ms  p99 ms    KB/s   busy"
              "  err  last error\n";
        for (const auto& w : r.workers) {
            if (!w.rest) continue;
            std::snprintf(line, sizeof line,
                          "  rest %3d %26s %8.2f %10.1f %7.1f %7.1f %7.1f %6llu %4llu  %s\n",
                          w.index, "", w.fps(), w.latency.p50, w.latency.p95, w.latency.p99,
                          w.bytes / r.windowS / 1e3, static_cast<unsigned long long>(w.busy),
                          static_cast<unsigned long long>(w.errors),
                          w.lastError.substr(0, 60).c_str());
            os << line;
        }
    }
    os << "\n  aggregate\n";
    if (o.sessions > 0) {
        std::snprintf(
            line, sizeof line,
            "    WebSocket: %.1f frames/s (%llu frames), per session min %.2f mean %.2f "
            "max %.2f, %.2f MB/s\n"
            "    input-to-frame latency ms: p50 %.1f  p95 %.1f  p99 %.1f  max %.1f  "
            "(%zu samples; %llu of %llu inputs merged into later frames)\n"
            "    dropped by the server: %lld (session stats), %s (/metrics delta)\n"
            "    first frame after the socket opens, ms: p50 %.1f  max %.1f  (%zu sessions)\n",
            r.wsFrames / r.windowS, static_cast<unsigned long long>(r.wsFrames), r.minSessionFps,
            r.meanSessionFps, r.maxSessionFps, r.wsBytes / r.windowS / 1e6, r.wsLatency.p50,
            r.wsLatency.p95, r.wsLatency.p99, r.wsLatency.max, r.wsLatency.count,
            static_cast<unsigned long long>(r.inputsSent - std::min(r.inputsSent, r.inputsEchoed)),
            static_cast<unsigned long long>(r.inputsSent),
            static_cast<long long>(r.serverDroppedStats),
            r.serverDroppedMetrics < 0 ? "n/a" : std::to_string(r.serverDroppedMetrics).c_str(),
            r.firstFrame.p50, r.firstFrame.max, r.firstFrame.count);
        os << line;
    }
    if (o.restConcurrency > 0) {
        std::string status;
        for (const auto& [s, n] : r.restStatus)
            status += " " + (s == 0 ? std::string("transport") : std::to_string(s)) + ":" +
                      std::to_string(n);
        std::snprintf(
            line, sizeof line,
            "    REST: %.1f req/s ok, %.2f MB/s, latency ms p50 %.1f  p95 %.1f  p99 %.1f  "
            "max %.1f; status%s\n",
            r.restOk / r.windowS, r.restBytes / r.windowS / 1e6, r.restLatency.p50,
            r.restLatency.p95, r.restLatency.p99, r.restLatency.max, status.c_str());
        os << line;
    }
    if (o.sessions > 0) {
        std::snprintf(line, sizeof line, "    per session: %.2f Mbit/s mean",
                      r.wsBytes * 8.0 / r.windowS / 1e6 / std::max(1, o.sessions));
        os << line;
        if (r.serverCpuS >= 0) {
            std::snprintf(line, sizeof line, "; server CPU %.2f cores (%.3f a session, all threads)",
                          r.serverCpuS, r.serverCpuS / std::max(1, o.sessions));
            os << line;
        }
        if (r.videoUnits > 0) {
            std::snprintf(line, sizeof line, "; H.264 encode %.2f ms a unit (%lld units)",
                          1000.0 * r.videoEncodeS / double(r.videoUnits),
                          static_cast<long long>(r.videoUnits));
            os << line;
            if (r.videoEconomySwitches >= 0)
                os << ", " << r.videoEconomySwitches << " economy switches";
        }
        os << "\n";
    }
    if (r.split.frames > 0) {
        const auto& sp = r.split;
        os << "    server split of " << sp.frames
           << " frames (from their headers: input in the server's kernel -> last byte in its kernel),"
              " ms p50/p99:\n"
              "     ";
        for (std::size_t i = 0; i < sp.stage.size(); ++i) {
            std::snprintf(line, sizeof line, " %s %.2f/%.2f", protocol::kPathMarkNames[i].data(),
                          sp.stage[i].p50, sp.stage[i].p99);
            os << line;
        }
        std::snprintf(line, sizeof line,
                      "\n      server %.2f/%.2f  client %.2f/%.2f  client - server %.2f/%.2f;"
                      " the server's spans are %.1f%% of the client's latency\n",
                      sp.server.p50, sp.server.p99, sp.client.p50, sp.client.p99,
                      sp.unaccounted.p50, sp.unaccounted.p99, 100.0 * sp.coverage);
        os << line;
    }
    os << "    errors: " << r.errors << "\n";
    if (r.nothingWorked) os << "  FAIL: no frame and no successful request\n";
    for (const auto& f : r.failures) os << "  FAIL: " << f << "\n";
    if (!r.nothingWorked && r.failures.empty()) os << "  PASS\n";
}

nlohmann::json toJson(const Report& r) {
    const auto& o = r.options;
    nlohmann::json sessions = nlohmann::json::array(), rest = nlohmann::json::array();
    for (const auto& w : r.workers) {
        nlohmann::json j = {{"index", w.index},
                            {"connected", w.connected},
                            {"fps", w.fps()},
                            {"frames", w.frames},
                            {"bytes", w.bytes},
                            {"bytes_per_s", w.bytes / r.windowS},
                            {"latency_ms", percentilesJson(w.latency)},
                            {"errors", w.errors},
                            {"last_error", w.lastError}};
        if (w.rest) {
            j["requests"] = w.inputsSent;
            j["busy"] = w.busy;
            rest.push_back(j);
        } else {
            j["session"] = w.sessionId;
            j["inputs_sent"] = w.inputsSent;
            j["inputs_echoed"] = w.inputsEchoed;
            j["server_dropped"] = w.serverDropped;
            j["first_frame_ms"] = w.firstFrameMs;
            sessions.push_back(j);
        }
    }
    nlohmann::json timeline = nlohmann::json::array();
    for (const auto& p : r.timeline)
        timeline.push_back({{"t", p.t},
                            {"fps", p.fps},
                            {"mbps", p.mbps},
                            {"rest_rps", p.restRps},
                            {"connected", p.connected},
                            {"errors", p.errors},
                            {"p50_ms", p.p50},
                            {"p99_ms", p.p99}});
    nlohmann::json split = {{"frames", r.split.frames},
                            {"server_ms", percentilesJson(r.split.server)},
                            {"client_ms", percentilesJson(r.split.client)},
                            {"unaccounted_ms", percentilesJson(r.split.unaccounted)},
                            {"coverage", r.split.coverage}};
    for (std::size_t i = 0; i < r.split.stage.size(); ++i)
        split["stages_ms"][std::string(protocol::kPathMarkNames[i])] =
            percentilesJson(r.split.stage[i]);
    nlohmann::json status = nlohmann::json::object();
    for (const auto& [s, n] : r.restStatus) status[s == 0 ? "transport" : std::to_string(s)] = n;
    return {
        {"options",
         {{"url", o.url},
          {"sessions", o.sessions},
          {"rate_hz", o.inputHz},
          {"open_loop", o.openLoop},
          {"spin", o.spin},
          {"stream_fps", o.streamFps},
          {"socket_sessions", o.socketSessions},
          {"width", o.width},
          {"height", o.height},
          {"desc", o.desc},
          {"rest", o.restConcurrency},
          {"duration_s", o.durationS},
          {"ramp_s", o.rampS},
          {"warmup_s", o.warmupS},
          {"min_fps", o.minFps},
          {"max_p99_ms", o.maxP99Ms},
          {"max_errors", o.maxErrors}}},
        {"server", r.serverInfo},
        {"window_s", r.windowS},
        {"aggregate",
         {{"ws",
           {{"frames", r.wsFrames},
            {"fps", r.wsFrames / r.windowS},
            {"session_fps",
             {{"min", r.minSessionFps}, {"mean", r.meanSessionFps}, {"max", r.maxSessionFps}}},
            {"bytes_per_s", r.wsBytes / r.windowS},
            {"latency_ms", percentilesJson(r.wsLatency)},
            {"server_split", split},
            {"first_frame_ms", percentilesJson(r.firstFrame)},
            {"inputs_sent", r.inputsSent},
            {"inputs_echoed", r.inputsEchoed},
            {"server_dropped_stats", r.serverDroppedStats},
            {"server_dropped_metrics", r.serverDroppedMetrics},
            {"mbit_s_per_session", r.wsBytes * 8.0 / r.windowS / 1e6 / std::max(1, o.sessions)},
            {"server_cpu_cores", r.serverCpuS},
            {"server_cpu_cores_per_session",
             r.serverCpuS >= 0 ? r.serverCpuS / std::max(1, o.sessions) : -1.0},
            {"video_units", r.videoUnits},
            {"video_encode_ms_per_unit",
             r.videoUnits > 0 ? 1000.0 * r.videoEncodeS / double(r.videoUnits) : -1.0},
            {"video_economy_switches", r.videoEconomySwitches}}},
          {"rest",
           {{"ok", r.restOk},
            {"rps", r.restOk / r.windowS},
            {"busy", r.restBusy},
            {"bytes_per_s", r.restBytes / r.windowS},
            {"latency_ms", percentilesJson(r.restLatency)},
            {"status", status}}},
          {"errors", r.errors}}},
        {"sessions", sessions},
        {"rest_workers", rest},
        {"timeline", timeline},
        {"failures", r.failures},
        {"nothing_worked", r.nothingWorked},
        {"pass", r.failures.empty() && !r.nothingWorked},
    };
}

void writeCsv(std::ostream& os, const Report& r) {
    os << "kind,index,session,fps,frames,bytes_per_s,p50_ms,p95_ms,p99_ms,max_ms,inputs_sent,"
          "inputs_echoed,server_dropped,busy,errors\n";
    for (const auto& w : r.workers)
        os << (w.rest ? "rest" : "ws") << ',' << w.index << ',' << w.sessionId << ',' << w.fps()
           << ',' << w.frames << ',' << w.bytes / r.windowS << ',' << w.latency.p50 << ','
           << w.latency.p95 << ',' << w.latency.p99 << ',' << w.latency.max << ',' << w.inputsSent
           << ',' << w.inputsEchoed << ',' << w.serverDropped << ',' << w.busy << ',' << w.errors
           << '\n';
}

int runLoadtest(const Options& o) {
    std::string error;
    if (!hostAllowed(o, error)) {
        std::cerr << "bodhi loadtest: " << error << "\n";
        return 2;
    }
    Report r;
    try {
        r = run(o);
    } catch (const std::exception& e) {
        std::cerr << "bodhi loadtest: " << e.what() << "\n";
        return 3;
    }
    printTable(std::cout, r);
    if (!o.jsonPath.empty()) {
        std::ofstream f(o.jsonPath);
        f << toJson(r).dump(1) << "\n";
        if (!f) std::cerr << "bodhi loadtest: could not write " << o.jsonPath << "\n";
    }
    if (!o.csvPath.empty()) {
        std::ofstream f(o.csvPath);
        writeCsv(f, r);
        if (!f) std::cerr << "bodhi loadtest: could not write " << o.csvPath << "\n";
    }
    if (r.nothingWorked) return 3;
    return r.failures.empty() ? 0 : 1;
}

}  // namespace bodhi::loadtest
