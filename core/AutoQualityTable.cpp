#include "core/AutoQualityTable.h"

#include <algorithm>
#include <cmath>

#include "core/Knobs.h"
#include "core/Paths.h"
#include "core/Validate.h"

#ifndef BODHI_DEFAULT_AUTO_QUALITY
#define BODHI_DEFAULT_AUTO_QUALITY "accuracy/auto_default.json"
#endif

namespace bodhi::core {

AutoQualityTable::AutoQualityTable(std::vector<AutoQualityEntry> entries, std::string source)
    : mSource(std::move(source)), mEntries(std::move(entries)) {
    if (!mEntries.empty()) mError.clear();
}

AutoQualityTable AutoQualityTable::unavailable(std::string source, std::string error) {
    AutoQualityTable t;
    t.mSource = std::move(source);
    t.mError = std::move(error);
    return t;
}

const AutoQualityEntry* AutoQualityTable::find(const std::string& scene, int width,
                                               int height) const {
    // Step 2: the target, "asked" if the scene has one, else its first entry's.
    const std::string* target = nullptr;
    for (const auto& e : mEntries) {
        if (e.scene != scene) continue;
        if (!target) target = &e.target;
        if (e.target == "asked") {
            target = &e.target;
            break;
        }
    }
    if (!target) return nullptr;
    // Step 3: nearest in pixel count on a log scale; ties to the larger size, then the earlier.
    const double want = std::log(double(std::max(width, 1)) * std::max(height, 1));
    const AutoQualityEntry* best = nullptr;
    double bestDistance = 0.0, bestPixels = 0.0;
    for (const auto& e : mEntries) {
        if (e.scene != scene || e.target != *target) continue;
        const double pixels = double(e.width) * e.height;
        const double distance = std::abs(std::log(pixels) - want);
        // 1e-9: two sizes the same ratio away (640x360 and 160x90 from 320x180) are a tie.
        if (!best || distance < bestDistance - 1e-9 ||
            (distance < bestDistance + 1e-9 && pixels > bestPixels)) {
            best = &e;
            bestDistance = distance;
            bestPixels = pixels;
        }
    }
    return best;
}

const AutoQualityEntry* AutoQualityTable::find(const std::string& scene) const {
    return find(scene, kUnsizedEntryWidth, kUnsizedEntryHeight);
}

const AutoQualityEntry* AutoQualityTable::entryFor(const std::string& scene, int width,
                                                   int height) const {
    if (const auto* e = find(scene, width, height)) return e;
    return find("default", width, height);
}

std::string AutoQualityTable::fallbackNote(const std::string& scene) const {
    if (find(scene) || !find("default")) return {};
    return "no quality=auto table for scene '" + scene.substr(0, 64) +
           "': using the default scene's (run bodhi quality on it for its own)";
}

void AutoQualityTable::check(const FrameDesc& desc) const {
    if (!desc.autoQuality) return;
    if (!loaded()) throw AutoQualityUnavailable(mError);
    if (!entryFor(desc.scene, desc.width, desc.height))
        throw ValidationError("quality", "no quality=auto table for scene '" +
                                             desc.scene.substr(0, 64) +
                                             "'; run bodhi quality on it");
}

const AutoQualityEntry* AutoQualityTable::apply(FrameDesc& desc) const {
    check(desc);
    if (!desc.autoQuality) return nullptr;
    const AutoQualityEntry* e = entryFor(desc.scene, desc.width, desc.height);
    desc.quality = e->quality;
    desc.jpegQuality = e->jpegQuality;
    return e;
}

std::string defaultAutoQualityPath(std::string_view dataDir) {
    return dataPath(dataDir, "auto_default.json", BODHI_DEFAULT_AUTO_QUALITY);
}

std::string describeQuality(const FrameDesc& d) {
    // The knobs quality=auto chooses (those `bodhi quality` sweeps without a history), then the
    // JPEG quality.
    std::string s;
    for (const auto& k : kQualityKnobs) {
        if (k.sweep.empty() || k.needsHistory) continue;
        s += std::string(k.wire) + "=" + knobText(k, d.quality) + ",";
    }
    return s + "jpeg_quality=" + std::to_string(d.jpegQuality);
}

std::string measuredSize(const AutoQualityEntry& e) {
    return std::to_string(e.width) + "x" + std::to_string(e.height);
}

}  // namespace bodhi::core
