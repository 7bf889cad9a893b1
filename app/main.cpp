// bodhi: one binary, subcommands. `render` draws frames to files; `serve` runs the service.
#include <cstdio>
#include <cstring>
#include <memory>

#include "accuracy/Commands.h"
#include "app/BenchCommand.h"
#include "app/RenderCommand.h"
#include "loadtest/Loadtest.h"
#include "renderer/Renderer.h"
#ifdef BODHI_HAVE_SERVER
#include "server/Serve.h"
#endif

namespace {
const char* kUsage =
    "usage: bodhi <command> [options]\n"
    "  render   render frames to PNG/JPEG/EXR (bodhi render --help)\n"
    "  bench    baseline vs fast path: per-pass GPU ms, readback, encode (bodhi bench --help)\n"
    "  serve    run the REST + WebSocket render service (bodhi serve --help)\n"
    "  loadtest drive a server with WebSocket sessions / REST renders (bodhi loadtest --help)\n"
    "  reference  ray-trace the truth for shadow, SSAO and sky irradiance (bodhi reference --help)\n"
    "  quality  sweep the quality knobs against the reference, chart, quality=auto table\n"
    "  --version  print the version\n";
}

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fputs(kUsage, stderr);
        return 2;
    }
    if (!std::strcmp(argv[1], "loadtest")) return bodhi::loadtest::loadtestCommand(argc - 1, argv + 1);
    if (!std::strcmp(argv[1], "render")) return bodhi::app::renderCommand(argc - 1, argv + 1);
    if (!std::strcmp(argv[1], "bench")) return bodhi::app::benchCommand(argc - 1, argv + 1);
    if (!std::strcmp(argv[1], "reference")) return bodhi::accuracy::referenceCommand(argc - 1, argv + 1);
    if (!std::strcmp(argv[1], "quality")) return bodhi::accuracy::qualityCommand(argc - 1, argv + 1);
#ifdef BODHI_HAVE_SERVER
    if (!std::strcmp(argv[1], "serve"))
        return bodhi::server::serveCommand(
            argc - 1, argv + 1, [](const bodhi::server::ServerConfig& c) {
                bodhi::render::RendererOptions o;
                o.gpuIndex = c.gpu;
                o.scenePath = c.scene == "default" ? std::string()
                                                   : c.scene;  // "default": the built dragon scene
                o.scenesDir = c.scenesDir;
                o.sceneLimits = c.sceneLimits;
                o.sceneCacheBytes = c.sceneCacheBytes;
                return std::unique_ptr<bodhi::protocol::FrameRenderer>(
                    std::make_unique<bodhi::render::Renderer>(o));
            });
#endif
    if (!std::strcmp(argv[1], "--version")) {
        std::printf("bodhi %s\n", BODHI_VERSION);
        return 0;
    }
    if (!std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
        std::fputs(kUsage, stdout);
        return 0;
    }
    std::fprintf(stderr, "bodhi: unknown command '%s'\n%s", argv[1], kUsage);
    return 2;
}
