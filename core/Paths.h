#pragma once
// Where the data files a `bodhi` binary needs live (the default scene and skies, the web client,
// the quality=auto table, the chart script). An installed binary, <prefix>/bin/bodhi, reads them
// from <prefix>/share/bodhi (CMake install(), the .deb); a binary in a build tree falls back to
// the build-tree paths compiled in. BODHI_DATA_DIR (or `bodhi serve --data-dir`) overrides the
// folder; the per-file flags (--web-root, --auto-quality, BODHI_ASSETS) still win over both.
// Nothing here is process state: the folder a command chose is passed to each user of it.
#include <string>
#include <string_view>

namespace bodhi::core {

/// The data folder: `chosen` (serve's --data-dir) if not empty, else $BODHI_DATA_DIR if set,
/// else <exe>/../share/bodhi if it exists, else "" (a build tree).
std::string dataDir(std::string_view chosen = {});
/// `dataDir`/`relative` when `dataDir` (a folder dataDir() gave) is not empty, else
/// `buildTreePath`.
std::string dataPath(std::string_view dataDir, std::string_view relative,
                     std::string_view buildTreePath);

}  // namespace bodhi::core
