// tinygltf with sandboxed files and bounded images (Sandbox.h).
#include "renderer/scene/gltf/Sandbox.h"

#include <stb/stb_image.h>

#include <algorithm>

#include "renderer/scene/gltf/Preflight.h"
#include "renderer/scene/gltf/Refusal.h"

namespace bodhi::scene::gltf {
namespace fs = std::filesystem;
namespace {

struct LoadContext {
    fs::path root;
    core::SceneLimits limits;
    std::string path;
    std::string refusal;  // first refusal raised inside a tinygltf callback
    std::uint64_t pixels = 0;
};

bool sandboxExists(const std::string& p, void* ud) {
    auto* s = static_cast<LoadContext*>(ud);
    std::error_code ec;
    return insideFolder(s->root, p) && fs::is_regular_file(p, ec);
}
std::string sandboxExpand(const std::string& p, void*) {
    return p;
}
bool sandboxRead(std::vector<unsigned char>* out, std::string* err, const std::string& p,
                 void* ud) {
    auto* s = static_cast<LoadContext*>(ud);
    if (!insideFolder(s->root, p)) {
        if (err) *err += "refused to read '" + p + "': outside the scene folder\n";
        return false;
    }
    return tinygltf::ReadWholeFile(out, err, p, nullptr);
}
bool sandboxWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err += "writing is not allowed while loading\n";
    return false;
}

// Reads the image's dimensions from its header and refuses it before any pixel is decoded.
bool loadImage(tinygltf::Image* image, const int index, std::string* err, std::string*, int, int,
               const unsigned char* bytes, int size, void* ud) {
    auto* c = static_cast<LoadContext*>(ud);
    const std::string el = "images[" + std::to_string(index) + "]";
    auto refuse = [&](const std::string& what) {
        if (c->refusal.empty()) c->refusal = what;
        if (err) *err += what + "\n";
        return false;
    };
    int w = 0, h = 0, comp = 0;
    if (!stbi_info_from_memory(bytes, size, &w, &h, &comp))
        return refuse(el + " is not a decodable PNG/JPEG: " + std::string(stbi_failure_reason()));
    const std::uint64_t px = std::uint64_t(w) * std::uint64_t(h);
    if (w <= 0 || h <= 0) return refuse(el + " has no pixels");
    if (px > c->limits.imagePixels)
        return refuse(el + " is " + std::to_string(w) + "x" + std::to_string(h) + " = " +
                      std::to_string(px) + " pixels, over the limit of " +
                      std::to_string(c->limits.imagePixels) + " (raise it with " +
                      limitFlag(&core::SceneLimits::imagePixels) + ")");
    c->pixels += px;
    if (c->pixels > c->limits.texturePixels)
        return refuse(el + " brings the images to " + std::to_string(c->pixels) +
                      " pixels, over the limit of " + std::to_string(c->limits.texturePixels) +
                      " (raise it with " + limitFlag(&core::SceneLimits::texturePixels) + ")");
    int dw = 0, dh = 0, dc = 0;
    stbi_uc* p = stbi_load_from_memory(bytes, size, &dw, &dh, &dc, 4);
    if (!p) return refuse(el + " does not decode: " + std::string(stbi_failure_reason()));
    image->width = dw;
    image->height = dh;
    image->component = 4;
    image->bits = 8;
    image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    image->image.assign(p, p + std::size_t(dw) * std::size_t(dh) * 4);
    stbi_image_free(p);
    return true;
}

}  // namespace

tinygltf::Model parseSandboxed(const std::string& path, const std::vector<char>& bytes, bool binary,
                               const fs::path& root, const core::SceneLimits& limits) {
    LoadContext ctx{root, limits, path, {}, 0};
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks({sandboxExists, sandboxExpand, sandboxRead, sandboxWrite, &ctx});
    loader.SetImageLoader(loadImage, &ctx);
    tinygltf::Model model;
    std::string err, warn;
    const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
    const auto size = unsigned(bytes.size());
    bool ok =
        binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, data, size, root.string())
               : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), size, root.string());
    if (!ctx.refusal.empty()) fail(path, ctx.refusal);
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
        std::replace(err.begin(), err.end(), '\n', ' ');
        fail(path, "not a loadable glTF 2.0 file: " + (err.empty() ? warn : err));
    }
    return model;
}

}  // namespace bodhi::scene::gltf
