#pragma once
// The command line of every `bodhi` subcommand, on CLI11: `--flag value` and `--flag=value`,
// help from the option declarations, environment variables named in it, exit code 2 for usage
// errors. The subcommands register themselves on the root app (app/*Command.cpp).
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "core/FrameDesc.h"
#include "core/Knobs.h"
#include "core/SceneLimits.h"

namespace bodhi::app {

/// Exit status of a usage error (bad flag, bad value): the same for every subcommand.
inline constexpr int kUsageExit = 2;

/// A flag whose value parsed but makes no sense (after parsing: a combination, a file suffix, a
/// FrameDesc that core::validate refused). Printed with the subcommand's name; exit 2.
struct UsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// A subcommand of the root app: `run` (set by the registering file, app/*Command.cpp) is what
/// it does once its flags are parsed, returning the exit status.
struct Command {
    CLI::App* app = nullptr;
    std::function<int()> run;
};

/// `--size WxH` onto desc.width/height (range checks are core::validate's).
void addSizeOption(CLI::App& app, core::FrameDesc& desc, const std::string& help);
/// A list default as --help shows it: the items joined by commas ("85,50").
template <class T>
std::string joined(const std::vector<T>& items) {
    std::ostringstream os;
    for (std::size_t i = 0; i < items.size(); ++i) os << (i ? "," : "") << items[i];
    return os.str();
}
/// `--sizes WxH[,WxH..]` onto `sizes` (replacing what it held), each size validated as a
/// FrameDesc's.
CLI::Option* addSizesOption(CLI::App& app, std::vector<std::pair<int, int>>& sizes,
                            const std::string& help);
/// The camera's flags (--eye, --target, --up, --fov, --near, --far) onto `camera`; `given` is
/// set when any of them is (the caller then uses it instead of the scene's framing camera).
void addCameraOptions(CLI::App& app, core::Camera& camera, bool& given);
/// A FrameDesc field's flag help from its table row: "what it is [range]".
std::string fieldHelp(const core::FieldRange& f);
/// `--NAME x,y,z`.
CLI::Option* addVec3Option(CLI::App& app, const std::string& name, core::Vec3& out,
                           const std::string& help);
/// One flag per core::kQualityKnobs entry whose flag is in `flags` (all when empty), with
/// the knob's description, range and default in the help.
void addQualityOptions(CLI::App& app, core::Quality& quality,
                       const std::vector<std::string>& flags = {});
/// `--jpeg-chroma 420|444` (core::kJpegChromaNames).
void addJpegChromaOption(CLI::App& app, core::JpegChroma& chroma);
/// --orbit-deg-s: the speed of the camera orbit a temporal history is run up along (degrees a
/// second at 30 frames a second; 0: at rest), for `bodhi reference` and `bodhi quality`.
void addOrbitOption(CLI::App& app, double& degPerS);
/// One flag per core::kSceneLimitFields entry (what a scene file may cost).
void addSceneLimitOptions(CLI::App& app, core::SceneLimits& limits);
/// core::validate(desc), a failure rethrown as a UsageError naming the field.
void validateDesc(const core::FrameDesc& desc);

/// "  BODHI_ASSETS  ..." lines for a subcommand's help footer.
std::string environmentHelp();

/// Parses argv against `root` (with its subcommands) and runs the chosen one. Usage errors
/// print "bodhi <cmd>: <what>" and the hint on stderr and return kUsageExit.
int runCommandLine(CLI::App& root, std::vector<Command>& commands, int argc, char** argv);

/// A root with the one subcommand `add` registers, for a binary that is only that command
/// (argv[0] is its name): it parses and prints exactly what `bodhi <name>` does.
int runStandalone(const std::function<Command(CLI::App&)>& add, int argc, char** argv);

}  // namespace bodhi::app
