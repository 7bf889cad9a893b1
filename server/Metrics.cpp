#include "server/Metrics.h"

#include <sstream>

namespace bodhi::server {

void Metrics::addFrame(const protocol::FrameImage& f) {
    std::lock_guard lock(mMutex);
    for (const auto& p : f.passes) {
        auto& s = mPassGpuMs[p.name];
        s.total += p.gpuMs;
        ++s.count;
    }
    mReadbackMs.total += f.readbackMs;
    ++mReadbackMs.count;
    mRenderCpuMs.total += f.cpuMs;
    ++mRenderCpuMs.count;
    mGpuTotalMs.total += f.gpuTotalMs;
    ++mGpuTotalMs.count;
    mLatencyMs.total += f.latencyMs;
    ++mLatencyMs.count;
}

void Metrics::addEncode(protocol::Encoder encoder, double ms, std::size_t bytes) {
    const auto i = static_cast<std::size_t>(encoder);
    mLastEncoder = encoder;
    std::lock_guard lock(mMutex);
    mEncodeMs.total += ms;
    ++mEncodeMs.count;
    mEncoderMs[i].total += ms;
    ++mEncoderMs[i].count;
    mEncoderBytes[i] += bytes;
}

std::uint64_t Metrics::encoded(protocol::Encoder e) const {
    std::lock_guard lock(mMutex);
    return mEncoderMs[static_cast<std::size_t>(e)].count;
}

std::string Metrics::prometheus(std::size_t sessions) const {
    std::ostringstream o;
    auto counter = [&](const char* name, const char* help, std::uint64_t v) {
        o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " counter\n"
          << name << ' ' << v << '\n';
    };
    auto gauge = [&](const char* name, const char* help, std::int64_t v) {
        o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " gauge\n"
          << name << ' ' << v << '\n';
    };
    auto summary = [&](const char* name, const char* help, const Sum& s) {
        o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " summary\n"
          << name << "_sum " << s.total << '\n'
          << name << "_count " << s.count << '\n';
    };
    counter("bodhi_frames_rendered_total", "frames rendered", framesRendered);
    counter("bodhi_render_errors_total", "frames whose render reported an error", renderErrors);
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
    counter("bodhi_connections_refused_total", "connections answered 503 over a limit",
            connectionsRefused);
    gauge("bodhi_connections", "open TCP connections", connections);
    gauge("bodhi_sessions", "live sessions", static_cast<std::int64_t>(sessions));
    gauge("bodhi_ws_connections", "open WebSocket connections", wsConnections);
    gauge("bodhi_ws_pending_frames", "frames waiting in socket mailboxes or being written",
          pendingFrames);
    gauge("bodhi_ws_pending_bytes", "bytes of those frames", pendingBytes);
    std::lock_guard lock(mMutex);
    o << "# HELP bodhi_pass_gpu_ms GPU milliseconds per render pass\n"
         "# TYPE bodhi_pass_gpu_ms summary\n";
    for (const auto& [name, s] : mPassGpuMs) {
        o << "bodhi_pass_gpu_ms_sum{pass=\"" << name << "\"} " << s.total << '\n';
        o << "bodhi_pass_gpu_ms_count{pass=\"" << name << "\"} " << s.count << '\n';
    }
    summary("bodhi_gpu_ms", "GPU milliseconds per frame", mGpuTotalMs);
    summary("bodhi_readback_ms", "pixel readback milliseconds per frame", mReadbackMs);
    summary("bodhi_render_cpu_ms", "wall milliseconds of the render call", mRenderCpuMs);
    summary("bodhi_encode_ms", "milliseconds per encoded stage image", mEncodeMs);
    summary("bodhi_frame_latency_ms", "milliseconds from submit to the frame back on the CPU",
            mLatencyMs);
    o << "# HELP bodhi_encoded_total stage images encoded, by encoder\n"
         "# TYPE bodhi_encoded_total counter\n";
    for (std::size_t i = 0; i < mEncoderMs.size(); ++i)
        o << "bodhi_encoded_total{encoder=\"" << protocol::kEncoderNames[i] << "\"} "
          << mEncoderMs[i].count << '\n';
    o << "# HELP bodhi_encoded_bytes_total encoded bytes, by encoder\n"
         "# TYPE bodhi_encoded_bytes_total counter\n";
    for (std::size_t i = 0; i < mEncoderBytes.size(); ++i)
        o << "bodhi_encoded_bytes_total{encoder=\"" << protocol::kEncoderNames[i] << "\"} "
          << mEncoderBytes[i] << '\n';
    o << "# HELP bodhi_encoder_ms milliseconds per stage image, by encoder\n"
         "# TYPE bodhi_encoder_ms summary\n";
    for (std::size_t i = 0; i < mEncoderMs.size(); ++i) {
        o << "bodhi_encoder_ms_sum{encoder=\"" << protocol::kEncoderNames[i] << "\"} "
          << mEncoderMs[i].total << '\n';
        o << "bodhi_encoder_ms_count{encoder=\"" << protocol::kEncoderNames[i] << "\"} "
          << mEncoderMs[i].count << '\n';
    }
    return o.str();
}

}  // namespace bodhi::server
