#include "server/Serve.h"

#include <pthread.h>
#include <signal.h>

#include <iostream>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/executor_work_guard.hpp>

#include "protocol/AutoQualityTable.h"
#include "server/Api.h"
#include "server/EncodePool.h"
#include "server/Metrics.h"
#include "server/Net.h"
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
          services{config, api, service, metrics},
          work(net::make_work_guard(ioc)) {}

    ServerConfig config;
    Metrics metrics;
    EncodePool pool;
    RenderService service;
    Api api;
    NetServices services;
    net::io_context ioc;
    net::executor_work_guard<net::io_context::executor_type> work;
    std::vector<std::shared_ptr<Listener>> listeners;
    std::vector<std::thread> ioThreads;
    bool started = false;
    bool stopped = false;
    int port = 0;
    int wsPort = 0;
};

Server::Server(ServerConfig config, RendererFactory factory)
    : mImpl(std::make_unique<Impl>(std::move(config), std::move(factory))) {
    if (mImpl->config.webRoot.empty()) mImpl->config.webRoot = defaultWebRoot();
    if (mImpl->config.autoQualityFile.empty())
        mImpl->config.autoQualityFile = protocol::defaultAutoQualityPath();
}

Server::~Server() { stop(); }

void Server::start() {
    Impl& m = *mImpl;
    if (m.started) return;
    m.service.start();  // throws what the factory threw
    try {
        auto main = std::make_shared<Listener>(m.ioc, m.config.host, m.config.port, m.services);
        m.listeners.push_back(main);
        m.port = main->port();
        m.wsPort = m.port;
        if (m.config.wsPort != 0 && m.config.wsPort != m.config.port) {
            // Same handlers on both: the extra port exists for proxies that split the traffic.
            auto ws = std::make_shared<Listener>(m.ioc, m.config.host, m.config.wsPort,
                                                 m.services);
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

void Server::stop() {
    Impl& m = *mImpl;
    if (!m.started || m.stopped) return;
    m.stopped = true;
    for (auto& l : m.listeners) l->close();
    // Render thread first (no new frames), then the encoders (no new deliveries), then the
    // network: connections die with the io_context's pending handlers.
    m.service.stop();
    m.pool.stop();
    m.work.reset();
    m.ioc.stop();
    for (auto& t : m.ioThreads) t.join();
    m.ioThreads.clear();
}

int Server::port() const { return mImpl->port; }
int Server::wsPort() const { return mImpl->wsPort; }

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

std::thread::id Server::renderThreadId() const { return mImpl->service.renderThreadId(); }
const ServerConfig& Server::config() const { return mImpl->config; }

int serveCommand(int argc, char** argv, RendererFactory factory) {
    ServerConfig config;
    std::string error;
    bool help = false;
    if (!parseServeArgs(argc, argv, config, error, help)) {
        std::cerr << "bodhi serve: " << error << "\n";
        printUsage(std::cerr);
        return 2;
    }
    if (help) {
        printUsage(std::cout);
        return 0;
    }
    // Block the stop signals in every thread we start; this one waits for them with sigwait.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    // A client vanishing mid-write must be an error code, not a process kill.
    signal(SIGPIPE, SIG_IGN);

    Server server(config, std::move(factory));
    try {
        server.start();
    } catch (const std::exception& e) {
        std::cerr << "bodhi serve: cannot start: " << e.what() << "\n";
        return 1;
    }
    std::cout << "bodhi serve: listening on " << server.url() << "\n";
    printConfig(std::cout, server.config());
    std::cout << "  try: curl -o frame.jpg -d '{\"width\":640,\"height\":360}' " << server.url()
              << "/api/v1/render\n"
              << "  stream: ws://" << config.host << ":" << server.wsPort() << "/api/v1/stream\n"
              << std::flush;
    int sig = 0;
    sigwait(&signals, &sig);
    std::cout << "bodhi serve: signal " << sig << ", stopping\n";
    server.stop();
    return 0;
}

}  // namespace bodhi::server
