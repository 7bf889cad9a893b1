#include "server/Metrics.h"

#include <dirent.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <iterator>
#include <sstream>

#ifndef BODHI_VERSION
#define BODHI_VERSION "unknown"
#endif

namespace bodhi::server {

namespace {

constexpr std::string_view kRoutes[] = {"/metrics",       "/api/v1/render", "/api/v1/sessions",
                                        "/api/v1/health", "/api/v1/info",   "/api/v1/stages",
                                        "/api/v1/scenes", "/api/v1/stream", "/api/v1/openapi.yaml"};

std::string_view methodLabel(std::string_view m) {
    for (std::string_view k : {"GET", "HEAD", "POST", "PATCH", "DELETE", "OPTIONS", "PUT"})
        if (m == k) return k;
    return "other";
}

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

void header(std::ostream& o, std::string_view name, std::string_view type, std::string_view help) {
    o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n';
}

/// `labels` is "" or `k="v",...` without braces.
void writeHistogram(std::ostream& o, std::string_view name, const std::string& labels,
                    const Histogram& h) {
    const std::string sep = labels.empty() ? "" : ",";
    std::uint64_t cumulative = 0;
    for (std::size_t i = 0; i < kDurationBuckets.size(); ++i) {
        cumulative += h.counts[i];
        o << name << "_bucket{" << labels << sep << "le=\"" << num(kDurationBuckets[i]) << "\"} "
          << cumulative << '\n';
    }
    o << name << "_bucket{" << labels << sep << "le=\"+Inf\"} " << h.count << '\n';
    const std::string braced = labels.empty() ? "" : "{" + labels + "}";
    o << name << "_sum" << braced << ' ' << num(h.sum) << '\n';
    o << name << "_count" << braced << ' ' << h.count << '\n';
}

/// Linux /proc figures of this process, as the Prometheus client libraries name them.
void writeProcess(std::ostream& o) {
    rusage u{};
    if (getrusage(RUSAGE_SELF, &u) == 0) {
        const double cpu = double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
                           double(u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
        header(o, "process_cpu_seconds_total", "counter", "user and system CPU time spent");
        o << "process_cpu_seconds_total " << num(cpu) << '\n';
    }
    std::ifstream statm("/proc/self/statm");
    long pages = 0, resident = 0;
    if (statm >> pages >> resident) {
        const double page = double(sysconf(_SC_PAGESIZE));
        header(o, "process_virtual_memory_bytes", "gauge", "virtual memory size");
        o << "process_virtual_memory_bytes " << num(pages * page) << '\n';
        header(o, "process_resident_memory_bytes", "gauge", "resident memory size");
        o << "process_resident_memory_bytes " << num(resident * page) << '\n';
    }
    if (DIR* d = opendir("/proc/self/fd")) {
        long fds = -1;  // the directory's own descriptor is in the listing
        while (dirent* e = readdir(d))
            if (e->d_name[0] != '.') ++fds;
        closedir(d);
        header(o, "process_open_fds", "gauge", "open file descriptors");
        o << "process_open_fds " << fds << '\n';
    }
    rlimit lim{};
    if (getrlimit(RLIMIT_NOFILE, &lim) == 0) {
        header(o, "process_max_fds", "gauge", "limit on open file descriptors");
        o << "process_max_fds " << num(double(lim.rlim_cur)) << '\n';
    }
    // Field 22 of /proc/self/stat: start time in clock ticks after boot.
    std::ifstream statIn("/proc/self/stat");
    std::ifstream uptimeIn("/proc/uptime");
    std::string stat((std::istreambuf_iterator<char>(statIn)), std::istreambuf_iterator<char>());
    double uptime = 0.0;
    const auto close = stat.rfind(')');
    if (close != std::string::npos && (uptimeIn >> uptime)) {
        std::istringstream rest(stat.substr(close + 2));
        std::string field;
        for (int i = 3; i <= 22 && rest >> field; ++i) {
            if (i != 22) continue;
            const double ticks = double(sysconf(_SC_CLK_TCK));
            const double bootEpoch = double(std::time(nullptr)) - uptime;
            header(o, "process_start_time_seconds", "gauge",
                   "start time of the process since the Unix epoch");
            o << "process_start_time_seconds " << num(bootEpoch + std::stod(field) / ticks) << '\n';
        }
    }
}

}  // namespace

void Histogram::observe(double seconds) {
    ++count;
    sum += seconds;
    for (std::size_t i = 0; i < kDurationBuckets.size(); ++i)
        if (seconds <= kDurationBuckets[i]) {
            ++counts[i];
            return;
        }
}

std::string_view routeLabel(std::string_view path) {
    for (std::string_view r : kRoutes)
        if (path == r) return r;
    if (path.starts_with("/api/v1/sessions/")) return "/api/v1/sessions/{id}";
    if (path.starts_with("/api/")) return "unknown_api";
    return "static";
}

void Metrics::addFrame(const core::FrameImage& f) {
    std::lock_guard lock(mMutex);
    for (const auto& p : f.passes) mPassGpu[p.name].observe(p.gpuMs / 1000.0);
    mReadback.observe(f.readbackMs / 1000.0);
    mRenderCpu.observe(f.cpuMs / 1000.0);
    mGpuTotal.observe(f.gpuTotalMs / 1000.0);
    mLatency.observe(f.latencyMs / 1000.0);
}

void Metrics::addEncode(core::Encoder encoder, double ms, std::size_t bytes) {
    const auto i = static_cast<std::size_t>(encoder);
    mLastEncoder = encoder;
    std::lock_guard lock(mMutex);
    mEncode[i].observe(ms / 1000.0);
    mEncoderBytes[i] += bytes;
}

void Metrics::addInputToFrame(double seconds) {
    std::lock_guard lock(mMutex);
    mInputToFrame.observe(seconds);
}

void Metrics::addInputPath(const std::array<double, protocol::kPathMarks>& stageSeconds) {
    double total = 0.0;
    std::lock_guard lock(mMutex);
    for (std::size_t i = 0; i < stageSeconds.size(); ++i) {
        mInputStage[i].observe(stageSeconds[i]);
        total += stageSeconds[i];
    }
    mInputToSocket.observe(total);
}

void Metrics::addHttp(std::string_view route, std::string_view method, int status, double seconds) {
    std::lock_guard lock(mMutex);
    mHttp[{std::string(route), std::string(methodLabel(method)), status}].observe(seconds);
}

void Metrics::addSent(core::ImageFormat format, std::size_t bytes) {
    const auto i = static_cast<std::size_t>(format);
    if (i >= mSentBytes.size()) return;
    ++mSentMessages[i];
    mSentBytes[i] += bytes;
}

std::uint64_t Metrics::encoded(core::Encoder e) const {
    std::lock_guard lock(mMutex);
    return mEncode[static_cast<std::size_t>(e)].count;
}

std::string Metrics::prometheus(std::size_t sessions) const {
    std::ostringstream o;
    auto counter = [&](const char* name, const char* help, std::uint64_t v) {
        header(o, name, "counter", help);
        o << name << ' ' << v << '\n';
    };
    auto gauge = [&](const char* name, const char* help, std::int64_t v) {
        header(o, name, "gauge", help);
        o << name << ' ' << v << '\n';
    };
    auto histogram = [&](const char* name, const char* help, const Histogram& h) {
        header(o, name, "histogram", help);
        writeHistogram(o, name, "", h);
    };
    header(o, "bodhi_build_info", "gauge", "always 1; the version of the running server");
    o << "bodhi_build_info{version=\"" << BODHI_VERSION << "\"} 1\n";
    counter("bodhi_frames_rendered_total", "frames rendered", framesRendered);
    counter("bodhi_frames_refined_total", "of those, still refinements of a view at rest",
            framesRefined);
    counter("bodhi_refinements_dropped_total",
            "of those, out of date when rendered (newer input came): not encoded, not sent",
            refinementsDropped);
    counter("bodhi_render_errors_total", "frames whose render reported an error", renderErrors);
    counter("bodhi_renders_abandoned_total",
            "queued REST renders dropped unrendered: their client closed the connection",
            rendersAbandoned);
    counter("bodhi_frames_sent_total", "WebSocket frames written to a client", framesSent);
    counter("bodhi_frames_dropped_total", "WebSocket frames replaced by a newer one unsent",
            framesDropped);
    counter("bodhi_bytes_sent_total", "encoded image bytes sent (REST and WebSocket)", bytesSent);
    counter("bodhi_http_requests_total", "HTTP requests handled", httpRequests);
    counter("bodhi_http_errors_total", "HTTP requests answered with an error", httpErrors);
    counter("bodhi_render_cache_hits_total", "REST renders served from the frame cache", cacheHits);
    counter("bodhi_not_modified_total", "REST renders answered 304", notModified);
    counter("bodhi_ws_messages_total", "WebSocket client messages received", wsMessagesIn);
    counter("bodhi_ws_errors_total", "WebSocket client messages rejected", wsErrors);
    counter("bodhi_ws_messages_coalesced_total",
            "WebSocket messages over --max-input-rate replaced by a newer one of their type",
            wsCoalesced);
    counter("bodhi_ws_flight_pauses_total",
            "times a socket's next frame waited for its bytes in flight to drain", wsFlightPauses);
    counter("bodhi_ws_read_pauses_total",
            "times a socket stopped reading until its input read allowance refilled", wsReadPauses);
    counter("bodhi_connections_refused_total", "connections answered 503 over a limit",
            connectionsRefused);
    counter("bodhi_video_economy_switches_total",
            "video streams re-opened with or without --video-economy-params (at an IDR)",
            videoEconomySwitches);
    gauge("bodhi_video_encoders_behind",
          "1 while the encode threads are behind (video streams code --video-economy-params)",
          videoEncodersBehind);
    gauge("bodhi_connections", "open TCP connections", connections);
    gauge("bodhi_sessions", "live sessions", static_cast<std::int64_t>(sessions));
    gauge("bodhi_ws_connections", "open WebSocket connections", wsConnections);
    gauge("bodhi_ws_pending_frames", "frames waiting in socket mailboxes or being written",
          pendingFrames);
    gauge("bodhi_ws_pending_bytes", "bytes of those frames", pendingBytes);
    gauge("bodhi_http_in_flight_requests", "HTTP requests read whose answer is not yet written",
          httpInFlight);
    std::lock_guard lock(mMutex);
    header(o, "bodhi_pass_gpu_seconds", "histogram", "GPU time per render pass");
    for (const auto& [name, h] : mPassGpu)
        writeHistogram(o, "bodhi_pass_gpu_seconds", "pass=\"" + name + "\"", h);
    histogram("bodhi_frame_gpu_seconds", "GPU time of a frame, all passes", mGpuTotal);
    histogram("bodhi_frame_readback_seconds",
              "render-thread time copying a frame's pixels out of the readback buffers", mReadback);
    histogram("bodhi_frame_render_thread_seconds",
              "render-thread time of a frame: recording it plus completing it (not GPU time)",
              mRenderCpu);
    histogram("bodhi_frame_latency_seconds",
              "time from a frame's submit to its pixels back on the CPU", mLatency);
    histogram("bodhi_input_to_frame_seconds",
              "time from a session input applied to the first frame with it encoded, ready to send",
              mInputToFrame);
    histogram("bodhi_input_to_socket_seconds",
              "time from a WebSocket input read off its socket to the last byte of the first "
              "frame echoing it handed to the kernel",
              mInputToSocket);
    header(o, "bodhi_input_stage_seconds", "histogram",
           "of bodhi_input_to_socket_seconds, the span ending at each stage, from the one before "
           "(applied: from the read)");
    for (std::size_t i = 0; i < mInputStage.size(); ++i)
        writeHistogram(o, "bodhi_input_stage_seconds",
                       "stage=\"" + std::string(protocol::kPathMarkNames[i]) + "\"",
                       mInputStage[i]);
    header(o, "bodhi_encode_seconds", "histogram", "time to encode one stage image, by encoder");
    for (std::size_t i = 0; i < mEncode.size(); ++i)
        writeHistogram(o, "bodhi_encode_seconds",
                       "encoder=\"" + std::string(core::kEncoderNames[i]) + "\"", mEncode[i]);
    header(o, "bodhi_encoded_total", "counter", "stage images encoded, by encoder");
    for (std::size_t i = 0; i < mEncode.size(); ++i)
        o << "bodhi_encoded_total{encoder=\"" << core::kEncoderNames[i] << "\"} "
          << mEncode[i].count << '\n';
    header(o, "bodhi_ws_sent_messages_total", "counter",
           "WebSocket frame messages written, by format (one a stage of a frame)");
    for (std::size_t i = 0; i < mSentMessages.size(); ++i)
        o << "bodhi_ws_sent_messages_total{format=\"" << core::kImageFormatNames[i] << "\"} "
          << mSentMessages[i].load() << '\n';
    header(o, "bodhi_ws_sent_bytes_total", "counter",
           "WebSocket frame bytes written, by format (headers included)");
    for (std::size_t i = 0; i < mSentBytes.size(); ++i)
        o << "bodhi_ws_sent_bytes_total{format=\"" << core::kImageFormatNames[i] << "\"} "
          << mSentBytes[i].load() << '\n';
    header(o, "bodhi_encoded_bytes_total", "counter", "encoded bytes, by encoder");
    for (std::size_t i = 0; i < mEncoderBytes.size(); ++i)
        o << "bodhi_encoded_bytes_total{encoder=\"" << core::kEncoderNames[i] << "\"} "
          << mEncoderBytes[i] << '\n';
    header(o, "bodhi_http_request_duration_seconds", "histogram",
           "time from an HTTP request read to its answer written, by route, method and status");
    for (const auto& [key, h] : mHttp) {
        const auto& [route, method, status] = key;
        writeHistogram(o, "bodhi_http_request_duration_seconds",
                       "route=\"" + route + "\",method=\"" + method + "\",code=\"" +
                           std::to_string(status) + "\"",
                       h);
    }
    writeProcess(o);
    return o.str();
}

}  // namespace bodhi::server
