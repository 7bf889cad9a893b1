#include "core/Paths.h"

#include <cstdlib>
#include <filesystem>

namespace bodhi::core {
namespace fs = std::filesystem;

namespace {

/// <prefix>/share/bodhi for /proc/self/exe = <prefix>/bin/<name>, if that folder exists.
std::string installedDir() {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) return {};
    const fs::path share = exe.parent_path().parent_path() / "share" / "bodhi";
    return fs::is_directory(share, ec) ? share.string() : std::string();
}

}  // namespace

std::string dataDir(std::string_view chosen) {
    if (!chosen.empty()) return std::string(chosen);
    if (const char* env = std::getenv("BODHI_DATA_DIR"); env && *env) return env;
    // Where the executable is does not change while it runs: looked up once.
    static const std::string installed = installedDir();
    return installed;
}

std::string dataPath(std::string_view dataDir, std::string_view relative,
                     std::string_view buildTreePath) {
    if (dataDir.empty()) return std::string(buildTreePath);
    return (fs::path(dataDir) / relative).string();
}

}  // namespace bodhi::core
