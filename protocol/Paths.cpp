#include "protocol/Paths.h"

#include <cstdlib>
#include <filesystem>
#include <mutex>

namespace bodhi::protocol {
namespace fs = std::filesystem;

namespace {

std::mutex gMutex;
std::string gOverride;

/// <prefix>/share/bodhi for /proc/self/exe = <prefix>/bin/<name>, if that folder exists.
std::string installedDir() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) return {};
    const fs::path share = exe.parent_path().parent_path() / "share" / "bodhi";
    return fs::is_directory(share, ec) ? share.string() : std::string();
}

}  // namespace

std::string dataDir() {
    {
        std::lock_guard lock(gMutex);
        if (!gOverride.empty()) return gOverride;
    }
    if (const char* env = std::getenv("BODHI_DATA_DIR"); env && *env) return env;
    static const std::string installed = installedDir();
    return installed;
}

void setDataDir(std::string dir) {
    std::lock_guard lock(gMutex);
    gOverride = std::move(dir);
}

std::string dataPath(std::string_view relative, std::string_view buildTreePath) {
    const std::string dir = dataDir();
    if (dir.empty()) return std::string(buildTreePath);
    return (fs::path(dir) / relative).string();
}

}  // namespace bodhi::protocol
