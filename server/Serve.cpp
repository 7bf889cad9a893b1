#include "server/Serve.h"

#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <thread>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>

#include "codec/Video.h"
#include "core/AutoQualityTable.h"
#include "core/Paths.h"
#include "server/Api.h"
#include "server/EncodePool.h"
#include "server/Listener.h"
#include "server/Log.h"
#include "server/Metrics.h"
#include "server/RenderService.h"

namespace bodhi::server {

namespace net = boost::asio;

// Members in dependency order: later ones use earlier ones, and are destroyed first.
struct Server::Impl {
    Impl(ServerConfig c, RendererFactory f)
        : config(std::move(c)),
          pool(config.encodeThreads > 0 ? config.encodeThreads
                                        : defaultEncodeThreads(config.ioThreads)),
          service(config, std::move(f), metrics, pool),
          api(config, service, pool, metrics),
          connections(config),
          services{config, api, service, metrics, connections},
          work(net::make_work_guard(ioc)) {}

    ServerConfig config;
    Metrics metrics;
    EncodePool pool;
    RenderService service;
    Api api;
    ConnectionTracker connections;
    NetServices services;
    net::io_context ioc;
    net::executor_work_guard<net::io_context::executor_type> work;
    std::vector<std::shared_ptr<Listener>> listeners;
    std::vector<std::thread> ioThreads;
    bool started = false;
    bool stopped = false;
    int port = 0;
    int wsPort = 0;
    std::uint64_t descriptorLimit = 0;  ///< RLIMIT_NOFILE's soft limit at start()
};

Server::Server(ServerConfig config, RendererFactory factory)
    : mImpl(std::make_unique<Impl>(std::move(config), std::move(factory))) {
    const std::string data = core::dataDir(mImpl->config.dataDir);
    if (mImpl->config.webRoot.empty()) mImpl->config.webRoot = defaultWebRoot(data);
    if (mImpl->config.autoQualityFile.empty())
        mImpl->config.autoQualityFile = core::defaultAutoQualityPath(data);
}

Server::~Server() {
    stop();
}

void Server::start() {
    Impl& m = *mImpl;
    if (m.started) return;
    if (m.config.tokens.empty() && !m.config.tokenFile.empty())
        m.config.tokens = loadTokens(m.config.tokenFile);
    // Without tokens anyone who can reach the port drives the GPU and every session: only the
    // local machine may, unless the operator says otherwise in so many words.
    if (m.config.tokens.empty() && !isLoopbackHost(m.config.host) && !m.config.insecureNoAuth)
        throw std::runtime_error("refusing to listen on " + m.config.host +
                                 " without --token-file (no authentication); give tokens, bind "
                                 "127.0.0.1, or pass --insecure-no-auth");
    // Every connection holds a descriptor: limits the process cannot honour would leave health
    // checks waiting in the backlog once accept() fails with EMFILE.
    if (rlimit rl{}; getrlimit(RLIMIT_NOFILE, &rl) == 0) {
        m.descriptorLimit = rl.rlim_cur;
        const std::string fitted = fitToDescriptors(m.config, rl.rlim_cur);
        if (!fitted.empty()) log::warn("serve", {{"message", fitted}});
    }
    m.service.start();  // throws what the factory threw
    try {
        auto main = std::make_shared<Listener>(m.ioc, m.config.host, m.config.port, m.services);
        m.listeners.push_back(main);
        m.port = main->port();
        m.wsPort = m.port;
        if (m.config.wsPort != 0 && m.config.wsPort != m.config.port) {
            // Same handlers on both: the extra port exists for proxies that split the traffic.
            auto ws = std::make_shared<Listener>(m.ioc, m.config.host, m.config.wsPort, m.services);
            m.listeners.push_back(ws);
            m.wsPort = ws->port();
        }
    } catch (...) {
        m.service.stop();
        throw;
    }
    m.api.setPorts(m.port, m.wsPort);
    for (auto& l : m.listeners) l->run();
    for (int i = 0; i < m.config.ioThreads; ++i) m.ioThreads.emplace_back([&m] { m.ioc.run(); });
    m.started = true;
}

namespace {
/// Waits until `done()` or the deadline; true when done.
template <class F>
bool waitUntil(std::chrono::steady_clock::time_point deadline, F done) {
    while (!done()) {
        if (std::chrono::steady_clock::now() >= deadline) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
}
}  // namespace

bool Server::drain(double seconds) {
    Impl& m = *mImpl;
    if (!m.started || m.stopped) return true;
    // Health turns 503 and new work is refused (503 shutting_down) while the port stays open
    // for the whole drain: a load balancer polling health sees `draining` before connections
    // are refused. The port closes in stop(), answering what waits in its backlog.
    m.service.beginDrain();
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(seconds));
    const bool finished = waitUntil(
        deadline, [&] { return m.service.jobsIdle() && m.metrics.httpInFlight.load() == 0; });
    stop();  // what is still queued is answered 503 there
    return finished;
}

void Server::stop() {
    Impl& m = *mImpl;
    if (!m.started || m.stopped) return;
    m.stopped = true;
    for (auto& l : m.listeners) l->close();
    // Render thread first (no new frames; queued renders are answered 503), then the encoders
    // (no new deliveries), then the network: connections die with the io_context's pending
    // handlers, so first let the answers already on their way reach their sockets.
    m.service.stop();
    waitUntil(std::chrono::steady_clock::now() + std::chrono::seconds(2),
              [&] { return m.metrics.httpInFlight.load() == 0; });
    waitUntil(std::chrono::steady_clock::now() + std::chrono::milliseconds(500),
              [&] { return m.metrics.wsConnections.load() == 0; });
    m.pool.stop();
    m.work.reset();
    m.ioc.stop();
    for (auto& t : m.ioThreads) t.join();
    m.ioThreads.clear();
}

int Server::port() const {
    return mImpl->port;
}
std::uint64_t Server::descriptorLimit() const {
    return mImpl->descriptorLimit;
}
int Server::wsPort() const {
    return mImpl->wsPort;
}

std::string Server::url() const {
    return "http://" + mImpl->config.host + ":" + std::to_string(mImpl->port);
}

ServerStats Server::stats() const {
    const Metrics& m = mImpl->metrics;
    ServerStats s;
    s.pendingFrames = m.pendingFrames;
    s.pendingBytes = m.pendingBytes;
    s.framesRendered = m.framesRendered;
    s.framesSent = m.framesSent;
    s.framesDropped = m.framesDropped;
    s.wsConnections = m.wsConnections;
    s.sessions = mImpl->service.sessionCount();
    return s;
}

std::thread::id Server::renderThreadId() const {
    return mImpl->service.renderThreadId();
}
const ServerConfig& Server::config() const {
    return mImpl->config;
}

namespace {
/// Start-up and shutdown lines: as they are in the text log format, one "serve" event with them
/// as its message in the JSON one (so every stdout line parses as JSON).
void say(const ServerConfig& c, const std::string& text) {
    if (c.logFormat == "json")
        log::notice("serve", {{"message", text}});
    else
        std::cout << text << std::flush;
}
}  // namespace

int runServer(const ServerConfig& config, RendererFactory factory) {
    {
        log::Level level = log::Level::Info;
        log::Format format = log::Format::Text;
        log::parseLevel(config.logLevel, level);  // both checked by the options
        log::parseFormat(config.logFormat, format);
        log::configure(level, format);
    }
    // Block the stop signals in every thread we start; this one waits for them with sigwait.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    // A client vanishing mid-write must be an error code, not a process kill.
    signal(SIGPIPE, SIG_IGN);
    // Every connection is a descriptor: allow as many as the hard limit (the connection limits
    // stay below it, see --max-connections).
    if (rlimit rl{}; getrlimit(RLIMIT_NOFILE, &rl) == 0 && rl.rlim_cur < rl.rlim_max) {
        rl.rlim_cur = rl.rlim_max;
        setrlimit(RLIMIT_NOFILE, &rl);
    }

    Server server(config, std::move(factory));
    try {
        server.start();
    } catch (const std::exception& e) {
        std::cerr << "bodhi serve: cannot start: " << e.what() << "\n";
        return 1;
    }
    {
        std::ostringstream banner;
        banner << "bodhi serve: listening on " << server.url() << "\n";
        printConfig(banner, server.config());
        banner << "  descriptors: " << server.descriptorLimit()
               << " (RLIMIT_NOFILE, soft limit raised to the hard one)\n";
        banner << "  try: curl -o frame.jpg -d '{\"width\":640,\"height\":360}' " << server.url()
               << "/api/v1/render\n"
               << "  stream: ws://" << config.host << ":" << server.wsPort() << "/api/v1/stream\n";
        // Which H.264 encoder video sessions get: found by opening an NVENC session, once.
        const auto& video = codec::video::encoderChoice();
        banner << "  video: " << (video.name.empty() ? std::string("none") : video.name) << " ("
               << video.note << ")\n";
        say(config, banner.str());
    }
    int sig = 0;
    sigwait(&signals, &sig);
    {
        std::ostringstream line;
        line << "bodhi serve: signal " << sig << ", draining (up to " << config.drainSeconds
             << " s; a second signal stops at once)\n";
        say(config, line.str());
    }
    // A second SIGINT/SIGTERM during the drain cuts it short.
    std::atomic<bool> drained{false};
    std::thread second([&] {
        int again = 0;
        sigwait(&signals, &again);
        if (!drained) {
            say(config, "bodhi serve: signal " + std::to_string(again) + " again, exiting now\n");
            std::_Exit(1);
        }
    });
    const bool finished = server.drain(config.drainSeconds);
    drained = true;
    say(config, std::string("bodhi serve: ") + (finished ? "drained" : "drain deadline reached") +
                    ", stopped\n");
    pthread_kill(second.native_handle(), SIGTERM);  // wake the waiter; it sees drained
    second.join();
    return 0;
}

}  // namespace bodhi::server
