#include "app/Cli.h"

#include <cstdio>

#include "core/Knobs.h"
#include "core/Validate.h"

namespace bodhi::app {
namespace {

std::vector<std::string> split(const std::string& v, char sep) {
    std::vector<std::string> out;
    std::size_t pos = 0;
    for (;;) {
        const std::size_t c = v.find(sep, pos);
        out.push_back(v.substr(pos, c == std::string::npos ? std::string::npos : c - pos));
        if (c == std::string::npos) return out;
        pos = c + 1;
    }
}

double number(const std::string& flag, const std::string& s) {
    std::size_t used = 0;
    double v = 0;
    try {
        v = std::stod(s, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (s.empty() || used != s.size())
        throw CLI::ValidationError(flag, "'" + s + "' is not a number");
    return v;
}

}  // namespace

void addSizeOption(CLI::App& app, core::FrameDesc& desc, const std::string& help) {
    app.add_option_function<std::string>(
           "--size",
           [&desc](const std::string& v) {
               const auto parts = split(v, 'x');
               if (parts.size() != 2)
                   throw CLI::ValidationError("--size", "takes WxH, e.g. 320x180");
               const double w = number("--size", parts[0]), h = number("--size", parts[1]);
               if (w != int(w) || h != int(h))
                   throw CLI::ValidationError("--size", "takes whole pixels, WxH");
               desc.width = int(w);
               desc.height = int(h);
           },
           help + "; each side " + core::describe(core::field::kWidth.range))
        ->type_name("WxH")
        ->default_str(std::to_string(desc.width) + "x" + std::to_string(desc.height));
}

CLI::Option* addSizesOption(CLI::App& app, std::vector<std::pair<int, int>>& sizes,
                            const std::string& help) {
    return app
        .add_option_function<std::vector<std::string>>(
            "--sizes",
            [&sizes](const std::vector<std::string>& v) {
                sizes.clear();
                for (const auto& s : v) {
                    const auto parts = split(s, 'x');
                    if (parts.size() != 2)
                        throw CLI::ValidationError("--sizes", "'" + s + "' is not WxH");
                    const double w = number("--sizes", parts[0]);
                    const double h = number("--sizes", parts[1]);
                    if (w != int(w) || h != int(h))
                        throw CLI::ValidationError("--sizes", "takes whole pixels, WxH");
                    core::FrameDesc d;
                    d.width = int(w);
                    d.height = int(h);
                    validateDesc(d);  // the one definition of the image-size range
                    sizes.emplace_back(d.width, d.height);
                }
            },
            help)
        ->delimiter(',')
        ->type_name("WxH[,WxH..]")
        ->default_str([&sizes] {
            std::string s;
            for (const auto& [w, h] : sizes)
                s += (s.empty() ? "" : ",") + std::to_string(w) + "x" + std::to_string(h);
            return s;
        }());
}

std::string fieldHelp(const core::FieldRange& f) {
    return std::string(f.description) + " " + core::describe(f.range);
}

void addCameraOptions(CLI::App& app, core::Camera& camera, bool& given) {
    const auto mark = [&given](CLI::Option* o) {
        o->each([&given](const std::string&) { given = true; });
    };
    mark(addVec3Option(app, "--eye", camera.eye, "camera position (default: framing the model)"));
    mark(addVec3Option(app, "--target", camera.target, "point the camera looks at"));
    mark(addVec3Option(app, "--up", camera.up, "camera up vector"));
    using namespace core::field;
    const auto flag = [](const core::FieldRange& f) { return std::string(f.flag); };
    mark(app.add_option(flag(kFovDeg), camera.fovDeg, fieldHelp(kFovDeg))->type_name("DEG"));
    mark(app.add_option(flag(kNear), camera.nearPlane, fieldHelp(kNear))->type_name("N"));
    mark(app.add_option(flag(kFar), camera.farPlane, fieldHelp(kFar))->type_name("F"));
}

CLI::Option* addVec3Option(CLI::App& app, const std::string& name, core::Vec3& out,
                           const std::string& help) {
    return app
        .add_option_function<std::string>(
            name,
            [name, &out](const std::string& v) {
                const auto parts = split(v, ',');
                if (parts.size() != 3) throw CLI::ValidationError(name, "takes x,y,z");
                for (std::size_t i = 0; i < 3; ++i) out[i] = float(number(name, parts[i]));
            },
            help)
        ->type_name("x,y,z");
}

void addQualityOptions(CLI::App& app, core::Quality& q, const std::vector<std::string>& flags) {
    using Kind = core::QualityKnob::Kind;
    for (const auto& k : core::kQualityKnobs) {
        const std::string flag(k.flag);
        if (!flags.empty() && std::find(flags.begin(), flags.end(), flag) == flags.end()) continue;
        std::string help = std::string(k.description) + ": quality." + std::string(k.wire);
        if (k.kind() == Kind::Bool) {
            app.add_flag_callback(
                flag, [&q, &k] { k.set(q, k.defaultValue() != 0 ? 0 : 1); },
                help + " = " + (k.defaultValue() != 0 ? "false" : "true"));
            continue;
        }
        help +=
            " " + core::describeValues(k) + " (default " + core::describeDefault(k) + ")";
        if (k.kind() == Kind::Enum) {
            std::vector<std::string> names(k.names.begin(), k.names.end());
            app.add_option_function<std::string>(
                   flag,
                   [&q, &k](const std::string& v) { k.set(q, core::enumIndex(k.names, v)); },
                   help)
                ->check(CLI::IsMember(names))
                ->type_name(std::string(k.metavar));
            continue;
        }
        app.add_option_function<std::string>(
               flag,
               [&q, &k, flag](const std::string& v) {
                   const double x = number(flag, v);
                   if (k.kind() == Kind::Int && x != double(int(x)))
                       throw CLI::ValidationError(flag, "takes an integer");
                   // The range itself is core::validate's (one definition, its message).
                   k.set(q, x);
               },
               help)
            ->type_name(std::string(k.metavar));
    }
}

void addOrbitOption(CLI::App& app, double& degPerS) {
    app.add_option("--orbit-deg-s", degPerS,
                   "the speed of the camera orbit the temporal frames run along, ending at the "
                   "view: degrees a second at 30 frames a second (0: at rest)")
        ->check(CLI::Range(0.0, 3600.0))
        ->capture_default_str();
}

void addJpegChromaOption(CLI::App& app, core::JpegChroma& chroma) {
    const std::vector<std::string> names(core::kJpegChromaNames.begin(),
                                         core::kJpegChromaNames.end());
    app.add_option_function<std::string>(
           "--jpeg-chroma",
           [&chroma](const std::string& v) {
               chroma = core::JpegChroma(core::enumIndex(core::kJpegChromaNames, v));
           },
           "JPEG chroma sampling: 420 halves Cb and Cr each way, 444 keeps them whole "
           "(jpeg_chroma; default " +
               std::string(core::kJpegChromaNames[std::size_t(chroma)]) + ")")
        ->check(CLI::IsMember(names))
        ->type_name("420|444");
}

void addSceneLimitOptions(CLI::App& app, core::SceneLimits& limits) {
    const core::SceneLimits defaults;
    for (const auto& f : core::kSceneLimitFields) {
        const std::string flag(f.flag);
        app.add_option_function<std::string>(
               flag,
               [&limits, &f, flag](const std::string& v) {
                   if (!core::setSceneLimit(limits, f, v))
                       throw CLI::ValidationError(flag, "takes a whole number from 1 to 2^62");
               },
               std::string(f.help) + " (default " + std::to_string(defaults.*f.member) + ")")
            ->type_name("N")
            ->group("What a scene file may cost (the loader refuses past these)");
    }
}

void validateDesc(const core::FrameDesc& desc) {
    try {
        core::validate(desc);
    } catch (const core::ValidationError& e) {
        std::string flag;
        for (const auto& k : core::kQualityKnobs)
            if (e.field == "quality." + std::string(k.wire))
                flag = " (" + std::string(k.flag) + ")";
        throw UsageError(e.field + flag + ": " + e.what());
    }
}

std::string environmentHelp() {
    return "Environment:\n"
           "  BODHI_ASSETS   folder with the default scene and skies (default: the build's "
           "asset folder)\n";
}

namespace {
int usageError(const std::string& who, const char* what) {
    std::fprintf(stderr, "%s: %s\nusage: %s [options] ('%s --help' lists them)\n", who.c_str(),
                 what, who.c_str(), who.c_str());
    return kUsageExit;
}
}  // namespace

int runCommandLine(CLI::App& root, std::vector<Command>& commands, int argc, char** argv) {
    auto who = [&] {
        for (const auto& c : commands)
            if (c.app->parsed()) return "bodhi " + c.app->get_name();
        return std::string("bodhi");
    };
    try {
        root.parse(argc, argv);
        for (auto& c : commands)
            if (c.app->parsed()) return c.run();
    } catch (const CLI::CallForHelp& e) {
        return root.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return root.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return root.exit(e);
    } catch (const CLI::Success&) {
        return 0;  // a flag that did its work (--list-stages)
    } catch (const CLI::ParseError& e) {
        return usageError(who(), e.what());
    } catch (const UsageError& e) {
        return usageError(who(), e.what());
    } catch (const std::exception& e) {
        // A set-up failure (a scene that does not load, no GPU): the command's own error.
        std::fprintf(stderr, "%s: %s\n", who().c_str(), e.what());
        return 1;
    }
    std::fputs(root.help().c_str(), stderr);
    return kUsageExit;
}

int runStandalone(const std::function<Command(CLI::App&)>& add, int argc, char** argv) {
    CLI::App root("bodhi", "bodhi");
    std::vector<Command> commands{add(root)};
    std::vector<char*> args{const_cast<char*>("bodhi")};
    args.insert(args.end(), argv, argv + argc);
    return runCommandLine(root, commands, int(args.size()), args.data());
}

}  // namespace bodhi::app
