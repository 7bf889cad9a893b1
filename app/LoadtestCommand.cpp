#include "app/LoadtestCommand.h"

#include <memory>

namespace bodhi::app {
namespace {
constexpr const char* kLoadtestAbout =
    "drive a server (or nginx in front of several) with WebSocket sessions orbiting the camera "
    "and/or a REST render hammer, for a fixed duration; exit 0 pass, 1 a threshold failed, "
    "2 bad flags or refused host, 3 nothing worked";
}  // namespace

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
    return runStandalone([](CLI::App& root) { return addLoadtestCommand(root); }, argc, argv);
}

}  // namespace bodhi::app
