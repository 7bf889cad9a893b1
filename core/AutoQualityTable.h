#pragma once
// quality=auto at serving time: the settings `bodhi quality` chose per scene (its
// auto_<scene>.json, read by protocol/AutoQualityJson.h; accuracy/auto_default.json is the default
// scene's), and the rule that picks one for a FrameDesc that asks for "quality": "auto". No GL, no
// HTTP: the server and `bodhi render` share it.
//
// Each entry is a choice measured at a frame size (width x height): the screen-space passes'
// error and cost depend on it (the SSAO radius covers more pixels in a larger frame), so
// `bodhi quality --sizes` measures one choice per size. The lookup rule:
//   1. the scene's own entries, else the "default" scene's (a scene nobody swept);
//   2. of those, the ones whose target is "asked" (the documented default ErrorTarget of
//      accuracy/AutoQuality.h), else those of the first entry's target;
//   3. of those, the one measured nearest the frame's size in pixel count on a log scale
//      (|ln(w h / (W H))| least, so 960x540 goes to 640x360 or 1280x720 by ratio, not by
//      difference); a tie goes to the larger measured size, then to the earlier entry.
// Knobs an entry does not name keep FrameDesc.h's defaults. resolution_scale is reported but not
// applied: the caller asked for a size and gets it (the shipped choices are all 1.0).
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/FrameDesc.h"

namespace bodhi::core {

/// The table could not be loaded, so no quality=auto request can be served (HTTP 503).
struct AutoQualityUnavailable : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// `bodhi quality`'s default frame size, and the size an entry without one is read as.
inline constexpr int kUnsizedEntryWidth = 320;
inline constexpr int kUnsizedEntryHeight = 180;

struct AutoQualityEntry {
    std::string scene;
    std::string target;              ///< "asked", "as-default", ...
    int width = kUnsizedEntryWidth;  ///< the frame size the choice was measured at
    int height = kUnsizedEntryHeight;
    Quality quality;
    int jpegQuality = kDefaultJpegQuality;
    double resolutionScale = 1.0;
    bool metAll = true;  ///< every knob found a passing value when it was chosen
};

class AutoQualityTable {
public:
    AutoQualityTable() = default;  ///< not loaded: every auto request is unavailable
    /// A loaded table of `entries` (at least one), read from `source`.
    AutoQualityTable(std::vector<AutoQualityEntry> entries, std::string source);
    /// A table `source` that could not be loaded: every auto request is unavailable, error() says
    /// why.
    static AutoQualityTable unavailable(std::string source, std::string error);

    bool loaded() const { return mError.empty(); }
    const std::string& error() const { return mError; }
    const std::string& source() const { return mSource; }
    const std::vector<AutoQualityEntry>& entries() const { return mEntries; }
    /// The entry of exactly `scene` for a width x height frame (steps 2 and 3 of the rule
    /// above), or null when the scene has none.
    const AutoQualityEntry* find(const std::string& scene, int width, int height) const;
    /// As find(), for a frame of the default size (kUnsizedEntryWidth x kUnsizedEntryHeight).
    const AutoQualityEntry* find(const std::string& scene) const;
    /// The entry quality=auto uses for `scene` at width x height: its own, else the "default"
    /// scene's (a scene nobody swept gets the default scene's choice; fallbackNote() says so),
    /// else null.
    const AutoQualityEntry* entryFor(const std::string& scene, int width, int height) const;
    /// "" when `scene` has its own entry; else one line saying the default scene's is used.
    std::string fallbackNote(const std::string& scene) const;

    /// No-op unless desc.autoQuality. Throws AutoQualityUnavailable when the table is not loaded
    /// and ValidationError (field "quality") when entryFor(desc.scene) is null.
    void check(const FrameDesc& desc) const;
    /// check(), then replaces desc.quality and desc.jpegQuality with the choice of
    /// entryFor(desc.scene, desc.width, desc.height); desc.autoQuality stays true (idempotent).
    /// Returns the entry, or null for a non-auto desc.
    const AutoQualityEntry* apply(FrameDesc& desc) const;

private:
    std::string mSource;
    std::string mError = "no quality=auto table loaded";
    std::vector<AutoQualityEntry> mEntries;
};

/// The default table: `dataDir`/auto_default.json for a data folder (core::dataDir), else the
/// compiled-in ${CMAKE_SOURCE_DIR}/accuracy/auto_default.json.
std::string defaultAutoQualityPath(std::string_view dataDir);

/// The applied settings in one line for a header or a log: each swept knob (kQualityKnobs) as
/// wire_name=value, then jpeg_quality.
std::string describeQuality(const FrameDesc& desc);

/// "WxH" of the size an entry was measured at (the X-Bodhi-Quality-Measured-Size header).
std::string measuredSize(const AutoQualityEntry& entry);

}  // namespace bodhi::core
