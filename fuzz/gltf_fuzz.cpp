// libFuzzer over scene::loadGltf: any bytes, as a .gltf or (with the binary magic) a .glb, must
// load or throw SceneError; never crash, hang, leak or allocate past the limits below (run with
// -rss_limit_mb). Small limits keep each input cheap, so the fuzzer explores rather than waits.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "renderer/scene/Scene.h"

namespace {

const std::filesystem::path& workDir() {
    static const std::filesystem::path dir = [] {
        auto d = std::filesystem::temp_directory_path() /
                 ("bodhi-fuzz-gltf-" + std::to_string(getpid()));
        std::filesystem::create_directories(d);
        return d;
    }();
    return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
    const auto path = (workDir() / (glb ? "input.glb" : "input.gltf")).string();
    if (FILE* f = std::fopen(path.c_str(), "wb")) {
        std::fwrite(data, 1, size, f);
        std::fclose(f);
    } else {
        return 0;
    }
    bodhi::core::SceneLimits limits;
    limits.fileBytes = 1 << 20;
    limits.triangles = 100000;
    limits.nodeInstances = 10000;
    limits.imagePixels = 1 << 20;
    limits.texturePixels = 4 << 20;
    try {
        bodhi::scene::loadGltf(path, limits);
    } catch (const bodhi::scene::SceneError&) {
    }
    return 0;
}
