// The load itself: one C++20 coroutine per WebSocket session (a writer that paces camera inputs,
// plus a reader) and per REST worker, spread over a few single-threaded io_contexts. Every
// worker lives on one io_context, so its state needs no locks; only the counters the progress
// line reads are atomic.
#include <utility>  // first: Boost 1.74's asio/awaitable.hpp uses std::exchange without it

#include <boost/asio/co_spawn.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/redirect_error.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/use_awaitable.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

#include "loadtest/Internal.h"
#include "loadtest/Loadtest.h"
#include "protocol/Stream.h"

namespace bodhi::loadtest {
namespace {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using net::use_awaitable;

constexpr std::size_t kMaxSamples = 1u << 20;  // per worker: bounds memory on long runs
constexpr auto kConnectTimeout = 5s;
constexpr auto kGrace = 6s;  // after the window: stats replies, closes, then a hard stop

// What the progress line reads while the I/O threads write.
struct Live {
    std::atomic<std::uint64_t> frames{0}, bytes{0}, rest{0}, errors{0};
    std::atomic<int> connected{0};
};

struct Worker {
    WorkerResult r;
    std::vector<std::pair<float, float>> samples;  ///< (seconds since t0, latency ms), all run
    /// The last frame's path sample (an index into r.paths): the next header says its write.
    std::optional<std::size_t> lastPath;
    std::map<int, std::uint64_t> status;  ///< REST only
};

struct RunCtx {
    const Options& o;
    Target target;
    Clock::time_point t0, windowStart, windowEnd;
    Live live;

    bool inWindow(Clock::time_point t) const { return t >= windowStart && t < windowEnd; }
    float since(Clock::time_point t) const { return std::chrono::duration<float>(t - t0).count(); }
    void fail(Worker& w, std::string message) {
        ++w.r.errors;
        w.r.lastError = std::move(message);
        ++live.errors;
    }
    void sample(Worker& w, Clock::time_point at, double ms) {
        if (w.samples.size() < kMaxSamples)
            w.samples.emplace_back(since(at), static_cast<float>(ms));
    }
};

double msBetween(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}

/// A camera orbiting the scene's centre: every session starts at its own angle.
nlohmann::json orbitCamera(const Options& o, int index, double tS) {
    constexpr double kPi = 3.14159265358979323846;
    const double a = index * 2.399963 + o.orbitDegPerS * tS * kPi / 180.0;  // golden-angle phases
    return {{"eye", {3.4 * std::cos(a), 1.3, 3.4 * std::sin(a)}}, {"target", {0.0, 0.45, 0.0}}};
}

struct HttpResult {
    int status = 0;  ///< 0: no response
    std::string body;
    std::string error;
};

/// One request on its own connection, for the rare calls around a session (create, delete).
net::awaitable<HttpResult> httpCall(const Target& t, http::verb verb, std::string path,
                                    std::string body) {
    const auto ex = co_await net::this_coro::executor;
    HttpResult out;
    beast::tcp_stream stream(ex);
    beast::error_code ec;
    tcp::resolver resolver(ex);
    const auto eps =
        co_await resolver.async_resolve(t.host, t.port, net::redirect_error(use_awaitable, ec));
    if (!ec) {
        stream.expires_after(kConnectTimeout);
        co_await stream.async_connect(eps, net::redirect_error(use_awaitable, ec));
    }
    if (ec) {
        out.error = "connect: " + ec.message();
        co_return out;
    }
    http::request<http::string_body> req{verb, path, 11};
    req.set(http::field::host, t.host + ":" + t.port);
    if (!body.empty()) req.set(http::field::content_type, "application/json");
    req.body() = std::move(body);
    req.prepare_payload();
    stream.expires_after(10s);
    co_await http::async_write(stream, req, net::redirect_error(use_awaitable, ec));
    beast::flat_buffer buf;
    http::response<http::string_body> res;
    if (!ec) co_await http::async_read(stream, buf, res, net::redirect_error(use_awaitable, ec));
    if (ec) {
        out.error = ec.message();
        co_return out;
    }
    out.status = static_cast<int>(res.result_int());
    out.body = std::move(res.body());
    stream.socket().shutdown(tcp::socket::shutdown_both, ec);
    co_return out;
}

// ---------------------------------------------------------------------------------------------
// WebSocket session

struct WsState {
    explicit WsState(const net::any_io_executor& ex) : ws(ex), wake(ex) {}
    websocket::stream<beast::tcp_stream> ws;
    net::steady_timer wake;  ///< the writer's pacing timer; the reader cancels it to wake it
    bool broken = false, closing = false, readerDone = false, statsReceived = false;
    std::uint64_t lastEchoed = 0, lastFrameId = ~0ull;
    Clock::time_point opened;  ///< when the upgrade request went out
    struct Sent {
        std::uint64_t seq = 0;
        Clock::time_point at;
    };
    std::array<Sent, 4096> sent{};  ///< ring by seq: send times for the latency lookup
};

std::string describe(const beast::error_code& ec, const websocket::stream<beast::tcp_stream>& ws) {
    if (ec == websocket::error::closed) {
        const auto& reason = ws.reason();
        return "closed by server (code " + std::to_string(reason.code) +
               (reason.reason.empty() ? std::string() : ", " + std::string(reason.reason)) + ")";
    }
    if (ec == net::error::eof || ec == net::error::connection_reset)
        return "connection lost without a close frame (" + ec.message() +
               "): the server or the proxy's backend went away";
    return ec.message();
}

net::awaitable<void> wsReader(RunCtx& run, Worker& w, std::shared_ptr<WsState> st) {
    beast::flat_buffer buf;
    for (;;) {
        beast::error_code ec;
        co_await st->ws.async_read(buf, net::redirect_error(use_awaitable, ec));
        const auto now = Clock::now();
        if (ec) {
            if (!st->closing) {
                st->broken = true;
                run.fail(w, "stream: " + describe(ec, st->ws));
            }
            break;
        }
        const auto data = buf.cdata();
        const std::span<const std::uint8_t> bytes(static_cast<const std::uint8_t*>(data.data()),
                                                  data.size());
        if (st->ws.got_binary()) {
            const auto h = protocol::decodeFrameHeader(bytes);
            if (!h) {
                run.fail(w, "binary message without a valid BODH header");
            } else {
                if (w.r.firstFrameMs < 0) w.r.firstFrameMs = msBetween(st->opened, now);
                const bool newFrame = h->frameId != st->lastFrameId;
                st->lastFrameId = h->frameId;
                run.live.bytes += bytes.size();
                if (newFrame) ++run.live.frames;
                if (run.inWindow(now)) {
                    w.r.bytes += bytes.size();
                    if (newFrame) ++w.r.frames;
                }
                if (newFrame) {
                    // The previous frame's write time comes in this one's header.
                    if (w.lastPath && h->prevWriteUs > 0)
                        w.r.paths[*w.lastPath].stageMs.back() = float(h->prevWriteUs / 1000.0);
                    w.lastPath.reset();
                }
                // Latency of an input = arrival of the first frame that reflects it. Open loop:
                // every input up to the echoed one is answered by this frame. Otherwise inputs
                // the server merged into a later frame have no frame of their own: not sampled.
                if (h->inputSeq > st->lastEchoed) {
                    const std::uint64_t from = run.o.openLoop ? st->lastEchoed + 1 : h->inputSeq;
                    st->lastEchoed = h->inputSeq;
                    for (std::uint64_t q = from; q <= h->inputSeq; ++q) {
                        const auto& s = st->sent[q % st->sent.size()];
                        if (s.seq != q) continue;
                        run.sample(w, now, msBetween(s.at, now));
                        if (q == h->inputSeq && run.inWindow(s.at)) ++w.r.inputsEchoed;
                    }
                    const auto& s = st->sent[h->inputSeq % st->sent.size()];
                    if (s.seq == h->inputSeq && run.inWindow(s.at) &&
                        h->pathUs[0] != protocol::kNoPath && w.r.paths.size() < kMaxSamples) {
                        PathSample p;
                        p.clientMs = float(msBetween(s.at, now));
                        std::uint32_t prev = 0;
                        for (std::size_t i = 0; i < protocol::kHeaderPathMarks; ++i) {
                            p.stageMs[i] =
                                float((h->pathUs[i] - std::min(prev, h->pathUs[i])) / 1000.0);
                            prev = std::max(prev, h->pathUs[i]);
                        }
                        p.stageMs.back() = -1;
                        w.r.paths.push_back(p);
                        w.lastPath = w.r.paths.size() - 1;
                    }
                }
            }
        } else {
            const auto j = nlohmann::json::parse(beast::buffers_to_string(data), nullptr, false);
            const std::string type = j.is_object() ? j.value("type", "") : "";
            if (type == "stats") {
                w.r.serverDropped = j.value("frames_dropped", std::int64_t{-1});
                st->statsReceived = true;
                st->wake.cancel();
            } else if (type == "error") {
                const auto& e = j["error"];
                run.fail(w,
                         "server error: " + e.value("code", "?") + ": " + e.value("message", ""));
            } else if (type == "session_ended") {
                run.fail(w, "session ended by the server");
            }
        }
        buf.consume(buf.size());
    }
    st->readerDone = true;
    st->wake.cancel();
}

net::awaitable<void> sendText(WsState& st, const std::string& text) {
    st.ws.text(true);
    co_await st.ws.async_write(net::buffer(text), use_awaitable);
}

/// Waits on the state's timer until `done()` or `deadline`; the reader cancels it on news.
template <typename Pred>
net::awaitable<void> waitFor(WsState& st, Clock::time_point deadline, Pred done) {
    while (!done() && Clock::now() < deadline) {
        st.wake.expires_at(deadline);
        beast::error_code ec;
        co_await st.wake.async_wait(net::redirect_error(use_awaitable, ec));
    }
}

/// A REST-created session outlives its socket: delete it, or it holds a slot until it idles out.
net::awaitable<void> deleteSession(RunCtx& run, Worker& w, const std::string& id, bool quiet) {
    if (id.empty()) co_return;
    const std::string path = "/api/v1/sessions/" + id;
    const std::string none;
    const HttpResult res = co_await httpCall(run.target, http::verb::delete_, path, none);
    if (res.status != 204 && !quiet)  // after a broken stream the backend may be gone: known
        run.fail(w, "delete session: " +
                        (res.status ? "HTTP " + std::to_string(res.status) : res.error));
}

net::awaitable<void> wsSessionBody(RunCtx& run, Worker& w, Clock::time_point startAt,
                                   std::string& createdId, bool& broken) {
    const auto ex = co_await net::this_coro::executor;
    const Options& o = run.o;
    {
        net::steady_timer t(ex, startAt);
        co_await t.async_wait(use_awaitable);
    }
    auto st = std::make_shared<WsState>(ex);
    auto& tcpLayer = beast::get_lowest_layer(st->ws);
    std::string streamPath = "/api/v1/stream";
    if (!o.socketSessions) {
        // Created with its desc, then joined: the server's first frame already has the asked
        // size and quality (a socket-created session first renders the default 1280x720 desc,
        // which on a slow device costs seconds before the load even starts).
        nlohmann::json desc = o.desc;
        desc["width"] = o.width;
        desc["height"] = o.height;
        if (!o.format.empty()) desc["format"] = o.format;
        desc["camera"] = orbitCamera(o, w.r.index, run.since(Clock::now()));
        const std::string path = "/api/v1/sessions";
        nlohmann::json create{{"desc", desc}};
        if (!o.adapt) create["adapt"] = false;
        const std::string body = create.dump();
        const HttpResult res = co_await httpCall(run.target, http::verb::post, path, body);
        const auto j = nlohmann::json::parse(res.body, nullptr, false);
        if (res.status != 201 || !j.is_object() || !j.contains("id") || !j["id"].is_string()) {
            run.fail(w, "create session: " + (res.status ? "HTTP " + std::to_string(res.status) +
                                                               " " + res.body.substr(0, 160)
                                                         : res.error));
            co_return;
        }
        createdId = j["id"].get<std::string>();
        streamPath += "?session=" + createdId;
    }
    try {
        tcp::resolver resolver(ex);
        const auto eps =
            co_await resolver.async_resolve(run.target.host, run.target.port, use_awaitable);
        tcpLayer.expires_after(kConnectTimeout);
        co_await tcpLayer.async_connect(eps, use_awaitable);
        tcpLayer.expires_never();
        // Inputs are small and latency-critical: Nagle would hold one back until the previous
        // one is acknowledged.
        tcpLayer.socket().set_option(tcp::no_delay(true));
        websocket::stream_base::timeout to{};
        to.handshake_timeout = kConnectTimeout;
        to.idle_timeout = 10s;  // a silent peer (host gone, not reset) ends the session
        to.keep_alive_pings = true;
        st->ws.set_option(to);
        st->ws.read_message_max(256u << 20);
        websocket::response_type res;
        beast::error_code ec;
        st->opened = Clock::now();
        co_await st->ws.async_handshake(res, run.target.host + ":" + run.target.port, streamPath,
                                        net::redirect_error(use_awaitable, ec));
        if (ec) {
            std::string why = "handshake: " + ec.message();
            if (res.result_int() != 0)
                why += " (HTTP " + std::to_string(res.result_int()) + " " +
                       res.body().substr(0, 160) + ")";
            run.fail(w, why);
            co_return;
        }
        beast::flat_buffer hello;
        co_await st->ws.async_read(hello, use_awaitable);
        const auto j =
            nlohmann::json::parse(beast::buffers_to_string(hello.cdata()), nullptr, false);
        if (!j.is_object() || j.value("type", "") != "hello") {
            run.fail(w, "expected a hello message first");
            co_return;
        }
        w.r.sessionId = j.value("session", "");
    } catch (const std::exception& e) {
        run.fail(w, std::string("connect: ") + e.what());
        co_return;
    }
    w.r.connected = true;
    ++run.live.connected;

    net::co_spawn(ex, wsReader(run, w, st), [st](std::exception_ptr) {
        st->readerDone = true;
        st->wake.cancel();
    });

    std::uint64_t seq = 0;
    auto send = [&](nlohmann::json msg) -> net::awaitable<void> {
        const auto now = Clock::now();
        msg["seq"] = ++seq;
        st->sent[seq % st->sent.size()] = {seq, now};
        if (run.inWindow(now)) ++w.r.inputsSent;
        co_await sendText(*st, msg.dump());
    };
    try {
        // The size, the extra desc and the first camera in one patch: the first frame is a real
        // one.
        nlohmann::json first = o.desc;
        first["type"] = "patch";
        first["width"] = o.width;
        first["height"] = o.height;
        if (!o.format.empty()) first["format"] = o.format;
        first["camera"] = orbitCamera(o, w.r.index, run.since(Clock::now()));
        co_await send(std::move(first));
        if (!o.adapt) co_await sendText(*st, R"({"type":"stream","adapt":false})");
        if (o.streamFps > 0) {
            const std::string stream =
                nlohmann::json{{"type", "stream"}, {"fps", o.streamFps}}.dump();
            co_await sendText(*st, stream);
        }

        const auto period = std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(1.0 / o.inputHz));
        auto next = Clock::now();
        while (!st->broken) {
            next += period;
            if (next >= run.windowEnd) break;
            // The reader cancels the timer when the stream breaks; otherwise keep the pace.
            co_await waitFor(*st, next, [&] { return st->broken; });
            if (st->broken) break;
            nlohmann::json camera = {
                {"type", "camera"}, {"camera", orbitCamera(o, w.r.index, run.since(Clock::now()))}};
            co_await send(std::move(camera));
            // A stalled server would queue our inputs without bound: skip ticks we missed.
            next = std::max(next, Clock::now() - period);
        }
        if (!st->broken) {
            // Named values, not literals, in co_await expressions: GCC 12 rejects a literal
            // there ("array used as initializer").
            const std::string statsRequest = R"({"type":"stats"})";
            co_await sendText(*st, statsRequest);
            co_await waitFor(*st, Clock::now() + 2s,
                             [&] { return st->statsReceived || st->broken; });
        }
    } catch (const std::exception& e) {
        if (!st->broken) run.fail(w, std::string("send: ") + e.what());
        st->broken = true;
    }
    st->closing = true;
    if (!st->broken) {
        tcpLayer.expires_after(2s);
        beast::error_code ec;
        co_await st->ws.async_close(websocket::close_code::normal,
                                    net::redirect_error(use_awaitable, ec));
    }
    co_await waitFor(*st, Clock::now() + 2s, [&] { return st->readerDone; });
    if (!st->readerDone) {
        tcpLayer.cancel();
        co_await waitFor(*st, Clock::now() + 1s, [&] { return st->readerDone; });
    }
    --run.live.connected;
    broken = st->broken;
}

net::awaitable<void> wsSession(RunCtx& run, Worker& w, Clock::time_point startAt) {
    std::string createdId;
    bool broken = false;
    co_await wsSessionBody(run, w, startAt, createdId, broken);
    co_await deleteSession(run, w, createdId, broken || !w.r.connected);
}

// ---------------------------------------------------------------------------------------------
// REST hammer

net::awaitable<void> restWorker(RunCtx& run, Worker& w, Clock::time_point startAt) {
    const auto ex = co_await net::this_coro::executor;
    const Options& o = run.o;
    net::steady_timer timer(ex, startAt);
    co_await timer.async_wait(use_awaitable);
    beast::tcp_stream stream(ex);
    beast::flat_buffer buf;
    bool open = false;
    auto pause = [&](auto d) -> net::awaitable<void> {
        timer.expires_after(d);
        beast::error_code ec;
        co_await timer.async_wait(net::redirect_error(use_awaitable, ec));
    };
    while (Clock::now() < run.windowEnd) {
        beast::error_code ec;
        if (!open) {
            tcp::resolver resolver(ex);
            const auto eps = co_await resolver.async_resolve(
                run.target.host, run.target.port, net::redirect_error(use_awaitable, ec));
            if (!ec) {
                stream.expires_after(kConnectTimeout);
                co_await stream.async_connect(eps, net::redirect_error(use_awaitable, ec));
            }
            if (ec) {
                ++w.status[0];
                run.fail(w, "connect: " + ec.message());
                co_await pause(200ms);
                continue;
            }
            open = true;
            stream.socket().set_option(tcp::no_delay(true), ec);
            if (!w.r.connected) ++run.live.connected;
            w.r.connected = true;
        }
        nlohmann::json desc = o.desc;
        desc["width"] = o.width;
        desc["height"] = o.height;
        // REST renders one image: a video format is the sessions' alone.
        if (!o.format.empty() && o.format != "h264") desc["format"] = o.format;
        // A new camera every request: the server's frame cache must not answer for the GPU.
        desc["camera"] = orbitCamera(o, w.r.index, run.since(Clock::now()));
        http::request<http::string_body> req{http::verb::post, "/api/v1/render", 11};
        req.set(http::field::host, run.target.host + ":" + run.target.port);
        req.set(http::field::content_type, "application/json");
        req.keep_alive(true);
        req.body() = desc.dump();
        req.prepare_payload();
        const auto sentAt = Clock::now();
        stream.expires_after(30s);
        co_await http::async_write(stream, req, net::redirect_error(use_awaitable, ec));
        http::response_parser<http::string_body> parser;
        parser.body_limit(256u << 20);
        if (!ec)
            co_await http::async_read(stream, buf, parser, net::redirect_error(use_awaitable, ec));
        const auto now = Clock::now();
        if (ec) {
            ++w.status[0];
            run.fail(w, "request: " + ec.message());
            stream.socket().close(ec);
            open = false;
            buf.clear();
            continue;
        }
        const auto& res = parser.get();
        const int status = static_cast<int>(res.result_int());
        ++w.status[status];
        ++run.live.rest;
        const bool counted = run.inWindow(sentAt);
        if (counted) ++w.r.inputsSent;
        if (status == 200) {
            run.live.bytes += res.body().size();
            run.sample(w, now, msBetween(sentAt, now));
            if (counted) {
                ++w.r.frames;
                w.r.bytes += res.body().size();
            }
        } else if (status == 503) {
            ++w.r.busy;  // the server's render queue is full: back off as Retry-After would
            co_await pause(50ms);
        } else {
            run.fail(w, "HTTP " + std::to_string(status) + ": " + res.body().substr(0, 160));
        }
        if (!res.keep_alive()) {
            stream.socket().close(ec);
            open = false;
        }
    }
    if (open) {
        beast::error_code ec;
        stream.socket().shutdown(tcp::socket::shutdown_both, ec);
    }
    if (w.r.connected) --run.live.connected;
}

}  // namespace

RawRun runWorkers(const Options& o, const Target& target) {
    RunCtx run{o, target, {}, {}, {}, {}};
    const int total = o.sessions + o.restConcurrency;
    std::vector<Worker> workers(static_cast<std::size_t>(total));
    run.t0 = Clock::now() + 20ms;
    const auto secs = [](double s) {
        return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
    };
    run.windowStart = run.t0 + secs(o.rampS + o.warmupS);
    run.windowEnd = run.windowStart + secs(o.durationS);

    const int nThreads = std::clamp(o.threads, 1, std::min(kMaxThreads, total));
    std::vector<std::unique_ptr<net::io_context>> contexts;
    for (int i = 0; i < nThreads; ++i) contexts.push_back(std::make_unique<net::io_context>(1));
    for (int i = 0; i < total; ++i) {
        Worker& w = workers[static_cast<std::size_t>(i)];
        const bool rest = i >= o.sessions;
        const int k = rest ? i - o.sessions : i;
        const int n = rest ? o.restConcurrency : o.sessions;
        w.r.rest = rest;
        w.r.index = k;
        const auto startAt = run.t0 + secs(n > 1 ? o.rampS * k / n : 0.0);
        auto onDone = [&run, &w](std::exception_ptr e) {
            if (!e) return;
            try {
                std::rethrow_exception(e);
            } catch (const std::exception& x) {
                run.fail(w, std::string("internal: ") + x.what());
            }
        };
        auto& ioc = *contexts[static_cast<std::size_t>(i % nThreads)];
        if (rest)
            net::co_spawn(ioc, restWorker(run, w, startAt), onDone);
        else
            net::co_spawn(ioc, wsSession(run, w, startAt), onDone);
    }

    std::atomic<int> finished{0};
    std::vector<std::thread> threads;
    for (auto& c : contexts)
        threads.emplace_back([&finished, ioc = c.get(), spin = o.spin] {
            if (spin) {
                while (!ioc->stopped()) ioc->poll();
            } else {
                ioc->run();
            }
            ++finished;
        });

    // Progress and the timeline, once a second, until every worker is done or the hard stop.
    RawRun out;
    const auto hardStop = run.windowEnd + kGrace;
    std::uint64_t lastFrames = 0, lastBytes = 0, lastRest = 0;
    auto tick = run.t0;
    while (finished.load() < nThreads && Clock::now() < hardStop) {
        tick += 1s;
        while (Clock::now() < tick && finished.load() < nThreads) std::this_thread::sleep_for(20ms);
        const double dt = std::chrono::duration<double>(Clock::now() - (tick - 1s)).count();
        TimelinePoint p;
        p.t = run.since(tick);
        const auto frames = run.live.frames.load(), bytes = run.live.bytes.load(),
                   rest = run.live.rest.load();
        p.fps = (frames - lastFrames) / dt;
        p.mbps = (bytes - lastBytes) / dt / 1e6;
        p.restRps = (rest - lastRest) / dt;
        p.connected = run.live.connected.load();
        p.errors = run.live.errors.load();
        lastFrames = frames, lastBytes = bytes, lastRest = rest;
        out.timeline.push_back(p);
        if (o.progress) {
            const char* phase = Clock::now() < run.windowStart ? "ramp/warm-up"
                                : Clock::now() < run.windowEnd ? "measuring"
                                                               : "finishing";
            char line[200];
            std::snprintf(line, sizeof line,
                          "[%6.1fs] %-12s connected %3d/%-3d  frames/s %7.1f  MB/s %7.2f  "
                          "rest req/s %6.1f  errors %llu\n",
                          p.t, phase, p.connected, total, p.fps, p.mbps, p.restRps,
                          static_cast<unsigned long long>(p.errors));
            std::cerr << line << std::flush;
        }
    }
    if (finished.load() < nThreads) {
        for (auto& c : contexts) c->stop();  // a worker stuck past the grace: stop hard
        out.hardStopped = true;
    }
    for (auto& t : threads) t.join();
    contexts.clear();  // destroys suspended coroutine frames while the workers still exist

    for (auto& w : workers) {
        for (const auto& [t, ms] : w.samples) {
            const auto at = run.t0 + secs(t);
            if (run.inWindow(at)) w.r.latencyMs.push_back(ms);
            out.timedSamples.emplace_back(t, w.r.rest, ms);
        }
        for (const auto& [s, n] : w.status) out.restStatus[s] += n;
        out.workers.push_back(std::move(w.r));
    }
    out.windowStartS = run.since(run.windowStart);
    return out;
}

}  // namespace bodhi::loadtest
