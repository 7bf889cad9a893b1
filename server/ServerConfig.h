#pragma once
// Process-wide settings of `bodhi serve`: defaults here, overridden by BODHI_* environment
// variables, overridden in turn by command-line flags. Printed at start-up.
#include <cstddef>
#include <cstdint>
#include <ostream>
#include <string>

#include "protocol/SceneLimits.h"

namespace bodhi::server {

struct ServerConfig {
    std::string host = "127.0.0.1";
    int port = 8080;        ///< 0 = any free port (tests)
    int wsPort = 0;         ///< 0 = WebSocket on `port` too; else an extra listener for it
    int gpu = -1;           ///< EGL device index for the renderer; -1: first hardware, else software
    std::string scene = "default";
    std::string scenesDir;              ///< every .gltf/.glb here is served by its file stem
    protocol::SceneLimits sceneLimits;  ///< what a scene file may cost (--max-triangles ...)
    std::uint64_t sceneCacheBytes = 2ull << 30;
    int maxSessions = 16;
    int maxSize = 4096;     ///< largest width or height a client may ask for (413 beyond)
    std::size_t maxBodyBytes = 64 * 1024;  ///< HTTP request body and WebSocket message limit
    std::string webRoot;    ///< static web-client files; empty = the compiled-in default
    /// quality=auto table (`bodhi quality`'s auto_<scene>.json); empty = the compiled-in
    /// accuracy/auto_default.json. A missing file only disables quality=auto (503).
    std::string autoQualityFile;
    int ioThreads = 2;
    /// 0: defaultEncodeThreads(ioThreads), the hardware threads less the render and I/O threads.
    int encodeThreads = 0;
    /// JPEG encoder for the final stage: true = the renderer's GPU encoder where it has one
    /// (TurboJPEG otherwise, automatically), false = always TurboJPEG ("--encoder cpu").
    bool gpuJpeg = true;
    int cacheFrames = 64;   ///< LRU of encoded REST frames
    std::size_t cacheBytes = 64u << 20;
    double sessionIdleS = 600.0;  ///< REST-created sessions nobody watches or touches expire
    int maxRenderQueue = 64;      ///< stateless renders waiting for the GPU (503 beyond)
    /// Session ids become "<prefix>-<hex>" so a load balancer can route a session to the backend
    /// that holds it by its id alone (deploy/nginx). [A-Za-z0-9_]{1,32}; empty: bare hex ids.
    std::string sessionPrefix;
};

/// Applies BODHI_* variables, then argv[1..] flags. argv[0] is the command name ("serve").
/// On a bad flag or value returns false with `error` set; `helpAsked` set on --help.
bool parseServeArgs(int argc, char** argv, ServerConfig& config, std::string& error,
                    bool& helpAsked);
void printUsage(std::ostream& os);
void printConfig(std::ostream& os, const ServerConfig& config);
/// The directory compiled in as the web client's build output.
std::string defaultWebRoot();

}  // namespace bodhi::server
