#pragma once
// quality=auto at serving time: the settings `bodhi quality` chose per scene, loaded from its
// auto_<scene>.json (accuracy/auto_default.json is the default scene's) and applied to a
// FrameDesc that asks for "quality": "auto". No GL, no HTTP: the server and `bodhi render` share
// it.
//
// The file is an array of choices (or one choice object), each
//   {"scene": "default", "target": "asked", "quality": {"shadow_map_size": 1024, ...},
//    "jpeg_quality": 95, "resolution_scale": 1.0, "met_all": true, ...}
// (other keys are ignored). Per scene the entry whose target is "asked" (the documented default
// ErrorTarget of accuracy/AutoQuality.h) is used, else the scene's first entry. Knobs the entry
// does not name keep FrameDesc.h's defaults. resolution_scale is reported but not applied: the
// caller asked for a size and gets it (the shipped choices are all 1.0).
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "protocol/FrameDesc.h"

namespace bodhi::protocol {

/// The table could not be loaded, so no quality=auto request can be served (HTTP 503).
struct AutoQualityUnavailable : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct AutoQualityEntry {
    std::string scene;
    std::string target;  ///< "asked", "as-default", ...
    Quality quality;
    int jpegQuality = 85;
    double resolutionScale = 1.0;
    bool metAll = true;  ///< every knob found a passing value when it was chosen
};

class AutoQualityTable {
public:
    AutoQualityTable() = default;  ///< not loaded: every auto request is unavailable

    /// Reads `path`. Never throws: a missing or bad file gives a table whose error() says why.
    static AutoQualityTable load(const std::string& path);
    /// Parses the document; throws std::runtime_error on a bad one.
    static AutoQualityTable fromJson(const nlohmann::json& doc, std::string source);

    bool loaded() const { return mError.empty(); }
    const std::string& error() const { return mError; }
    const std::string& source() const { return mSource; }
    const std::vector<AutoQualityEntry>& entries() const { return mEntries; }
    /// The entry for exactly `scene`, or null.
    const AutoQualityEntry* find(const std::string& scene) const;
    /// The entry quality=auto uses for `scene`: its own, else the "default" scene's (a scene
    /// nobody swept gets the default scene's choice; fallbackNote() says so), else null.
    const AutoQualityEntry* entryFor(const std::string& scene) const;
    /// "" when `scene` has its own entry; else one line saying the default scene's is used.
    std::string fallbackNote(const std::string& scene) const;

    /// No-op unless desc.autoQuality. Throws AutoQualityUnavailable when the table is not loaded
    /// and ValidationError (field "quality") when entryFor(desc.scene) is null.
    void check(const FrameDesc& desc) const;
    /// check(), then replaces desc.quality and desc.jpegQuality with entryFor(desc.scene)'s
    /// choice; desc.autoQuality stays true (idempotent). Returns the entry, or null for a
    /// non-auto desc.
    const AutoQualityEntry* apply(FrameDesc& desc) const;

private:
    std::string mSource;
    std::string mError = "no quality=auto table loaded";
    std::vector<AutoQualityEntry> mEntries;
};

/// The compiled-in table: ${CMAKE_SOURCE_DIR}/accuracy/auto_default.json.
std::string defaultAutoQualityPath();

/// The applied settings in one line for a header or a log: each swept knob (kQualityKnobs) as
/// wire_name=value, then jpeg_quality.
std::string describeQuality(const FrameDesc& desc);

}  // namespace bodhi::protocol
