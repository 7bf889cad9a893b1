// `bodhi serve` with FakeRenderer instead of the GPU renderer: real processes for the nginx
// deployment test and deploy/run-local.sh dry runs, starting in milliseconds. BODHI_FAKE_SLEEP_MS
// sets the simulated render cost, BODHI_FAKE_FAIL_EXPOSURE a desc that fails, BODHI_FAKE_JPEG_KB
// the size of every JPEG frame (as the GPU renderer's GPU-encoded frames come: no CPU encode).
#include <cstdlib>
#include <memory>

#include "app/ServeCommand.h"
#include "server/Serve.h"
#include "tests/server/FakeRenderer.h"

int main(int argc, char** argv) {
    bodhi::test::FakeRenderer::Options options;
    if (const char* ms = std::getenv("BODHI_FAKE_SLEEP_MS")) options.sleepMs = std::atoi(ms);
    if (const char* kb = std::getenv("BODHI_FAKE_JPEG_KB")) {
        options.jpegKb = std::atoi(kb);
        options.gpuJpeg = options.jpegKb > 0;
    }
    // A desc with this exposure fails its render (the 500 of tests/server/ops_test.py).
    if (const char* e = std::getenv("BODHI_FAKE_FAIL_EXPOSURE")) {
        options.failExposure = static_cast<float>(std::atof(e));
        options.failThrows = false;
    }
    // argv[1] is "serve", as for the real binary, so scripts can swap one for the other.
    return bodhi::app::serveMain(
        argc - 1, argv + 1, [options](const bodhi::server::ServerConfig&) {
            return std::make_unique<bodhi::test::FakeRenderer>(options);
        });
}
