#include "app/ServeCommand.h"

#include <memory>
#include <stdexcept>

namespace bodhi::app {
namespace {

constexpr const char* kServeAbout =
    "run the REST + WebSocket render service (/api/v1, /api/v1/stream); every flag can also be "
    "set by the environment variable shown, flags win";

}  // namespace

void addServeOptions(CLI::App& app, server::ServerConfig& config) {
    const server::ServerConfig defaults;
    for (const auto& o : server::serveOptions()) {
        const std::string flag(o.flag);
        CLI::Option* opt = nullptr;
        if (o.takesValue) {
            opt = app.add_option_function<std::string>(
                flag,
                [&config, &o, flag](const std::string& v) {
                    bool ok = false;
                    try {
                        ok = o.set(config, v);
                    } catch (const std::invalid_argument& e) {
                        throw CLI::ValidationError(flag, "bad value '" + v + "': " + e.what());
                    }
                    if (!ok) throw CLI::ValidationError(flag, "bad value '" + v + "'");
                },
                std::string(o.help));
            opt->type_name("V");
            // The default, from ServerConfig's initialisers: help text never restates it.
            if (o.set.show && !o.set.show(defaults).empty()) opt->default_str(o.set.show(defaults));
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
    return runStandalone([&](CLI::App& root) { return addServeCommand(root, factory); }, argc,
                         argv);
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

}  // namespace bodhi::app
