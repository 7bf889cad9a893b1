#pragma once
// The server's request path without sockets, for the fuzzers: RenderService on FakeRenderer, the
// encoder pool and the REST router, set up once per process.
#include <filesystem>
#include <fstream>
#include <memory>

#include "server/Api.h"
#include "server/EncodePool.h"
#include "server/Metrics.h"
#include "server/RenderService.h"
#include "tests/server/FakeRenderer.h"

namespace bodhi::fuzz {

inline const char* kFuzzToken = "fuzz-token-0123456789";

struct FuzzServer {
    FuzzServer() {
        namespace fs = std::filesystem;
        const fs::path root = fs::temp_directory_path() / "bodhi-fuzz-web";
        fs::create_directories(root / "js");
        std::ofstream(root / "index.html") << "<h1>client</h1>";
        std::ofstream(root / "js" / "app.js") << "1";
        config.webRoot = root.string();
        config.maxSize = 64;  // renders stay cheap
        config.maxSessions = 4;
        // The fake renderer costs nothing, but the cost model predicts from llvmpipe priors (the
        // first frame draws 64 sky maps): a tight budget would refuse the harness its session.
        config.maxRenderMs = 1e6;
        config.tokens = {kFuzzToken};
        config.allowOrigins = {"https://ok.example"};
        config.autoQualityFile = "/nonexistent";
        pool = std::make_unique<server::EncodePool>(1);
        service = std::make_unique<server::RenderService>(
            config,
            [](const server::ServerConfig&) {
                return std::make_unique<test::FakeRenderer>(test::FakeRenderer::Options{});
            },
            metrics, *pool);
        service->start();
        api = std::make_unique<server::Api>(config, *service, *pool, metrics);
    }
    /// Ends every session, so that one input's sessions do not change the next one's limits.
    void reset() {
        for (const auto& s : service->sessions()) service->deleteSession(s.id);
    }

    server::ServerConfig config;
    server::Metrics metrics;
    std::unique_ptr<server::EncodePool> pool;
    std::unique_ptr<server::RenderService> service;
    std::unique_ptr<server::Api> api;
};

inline FuzzServer& fuzzServer() {
    static FuzzServer* s = new FuzzServer();  // never destroyed: threads outlive main's return
    return *s;
}

}  // namespace bodhi::fuzz
