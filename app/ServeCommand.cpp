#include "app/ServeCommand.h"

#include <memory>

namespace bodhi::app {
namespace {

constexpr const char* kServeAbout =
    "run the REST + WebSocket render service (/api/v1, /api/v1/stream); every flag can also be "
    "set by the environment variable shown, flags win";
constexpr const char* kLoadtestAbout =
    "drive a server (or nginx in front of several) with WebSocket sessions orbiting the camera "
    "and/or a REST render hammer, for a fixed duration; exit 0 pass, 1 a threshold failed, "
    "2 bad flags or refused host, 3 nothing worked";

// One root with one subcommand, so a standalone binary parses and prints exactly what
// `bodhi <name>` does.
template <class Add>
int standalone(const char* name, int argc, char** argv, Add add) {
    CLI::App root("bodhi", "bodhi");
    std::vector<Command> commands{add(root)};
    std::vector<char*> args{const_cast<char*>("bodhi")};
    args.insert(args.end(), argv, argv + argc);
    (void)name;
    return runCommandLine(root, commands, int(args.size()), args.data());
}

}  // namespace

void addServeOptions(CLI::App& app, server::ServerConfig& config) {
    for (const auto& o : server::serveOptions()) {
        const std::string flag(o.flag);
        CLI::Option* opt = nullptr;
        if (o.takesValue) {
            opt = app.add_option_function<std::string>(
                flag,
                [&config, &o, flag](const std::string& v) {
                    if (!o.set(config, v))
                        throw CLI::ValidationError(flag, "bad value '" + v + "'");
                },
                std::string(o.help));
            opt->type_name("V");
        } else {
            opt = app.add_flag_function(
                flag, [&config, &o](std::int64_t n) { o.set(config, n > 0 ? "1" : "0"); },
                std::string(o.help));
        }
        opt->envname(std::string(o.env));
    }
}

Command addServeCommand(CLI::App& root, server::RendererFactory factory) {
    auto config = std::make_shared<server::ServerConfig>();
    CLI::App* app = root.add_subcommand("serve", kServeAbout);
    addServeOptions(*app, *config);
    app->footer(environmentHelp());
    return {app, [config, factory] {
                std::string error;
                if (!server::finishServeConfig(*config, error)) throw UsageError(error);
                return server::runServer(*config, factory);
            }};
}

int serveMain(int argc, char** argv, server::RendererFactory factory) {
    return standalone("serve", argc, argv,
                      [&](CLI::App& root) { return addServeCommand(root, factory); });
}

bool parseServeArgs(int argc, char** argv, server::ServerConfig& config, std::string& error,
                    bool& helpAsked) {
    helpAsked = false;
    CLI::App app("bodhi serve", "serve");
    addServeOptions(app, config);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
        helpAsked = true;
        return true;
    } catch (const CLI::ParseError& e) {
        error = e.what();
        return false;
    }
    return server::finishServeConfig(config, error);
}

std::string serveHelp() {
    server::ServerConfig config;
    CLI::App app(kServeAbout, "bodhi serve");
    addServeOptions(app, config);
    app.footer(environmentHelp());
    return app.help();
}

void addLoadtestOptions(CLI::App& app, loadtest::Options& options) {
    for (auto& f : loadtest::loadtestFlags(options)) {
        auto set = f.set;
        const std::string flag = f.flag;
        if (f.metavar.empty()) {
            app.add_flag_callback(
                flag, [set] { set("1"); }, f.help);
            continue;
        }
        app.add_option_function<std::vector<std::string>>(
               flag,
               [set, flag](const std::vector<std::string>& values) {
                   for (const auto& v : values)
                       if (!set(v)) throw CLI::ValidationError(flag, "bad value '" + v + "'");
               },
               f.help)
            ->type_name(f.metavar)
            ->multi_option_policy(flag == "--allow-host" ? CLI::MultiOptionPolicy::TakeAll
                                                         : CLI::MultiOptionPolicy::TakeLast);
    }
}

Command addLoadtestCommand(CLI::App& root) {
    auto options = std::make_shared<loadtest::Options>();
    CLI::App* app = root.add_subcommand("loadtest", kLoadtestAbout);
    addLoadtestOptions(*app, *options);
    return {app, [options] {
                std::string error;
                if (!loadtest::checkLoadtestOptions(*options, error)) throw UsageError(error);
                return loadtest::runLoadtest(*options);
            }};
}

int loadtestMain(int argc, char** argv) {
    return standalone("loadtest", argc, argv,
                      [](CLI::App& root) { return addLoadtestCommand(root); });
}

}  // namespace bodhi::app
