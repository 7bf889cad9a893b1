// bodhi: one binary, subcommands. Each app/*Command.cpp declares its flags and calls into its
// library; this file only assembles them (CLI11) and adds --version and `bodhi help [cmd]`.
#include <cstdio>
#include <memory>

#include "app/AccuracyCommands.h"
#include "app/BenchCommand.h"
#include "app/Cli.h"
#include "app/LoadtestCommand.h"
#include "app/RenderCommand.h"
#include "app/ServeCommand.h"
#include "app/VideoCommand.h"
#include "core/Version.h"
#include "renderer/Renderer.h"

namespace {

std::unique_ptr<bodhi::core::FrameRenderer> makeRenderer(const bodhi::server::ServerConfig& c) {
    bodhi::render::RendererOptions o;
    o.gpuIndex = c.gpu;
    o.scenePath = c.scene == "default" ? std::string() : c.scene;  // "default": the built scene
    o.scenesDir = c.scenesDir;
    o.sceneLimits = c.sceneLimits;
    o.sceneCacheBytes = c.sceneCacheBytes;
    o.dataDir = c.dataDir;  // the assets come from the folder the web root and table came from
    o.warmUp = true;  // the first session's first frame does not draw the per-scene maps
    return std::make_unique<bodhi::render::Renderer>(o);
}

}  // namespace

int main(int argc, char** argv) {
    using namespace bodhi::app;
    CLI::App root("bodhi: a headless deferred renderer, its service and its accuracy tools",
                  "bodhi");
    root.set_version_flag("--version", std::string("bodhi ") + bodhi::kVersion);
    root.require_subcommand(0, 1);
    std::vector<Command> commands{
        addRenderCommand(root),   addBenchCommand(root),     addServeCommand(root, makeRenderer),
        addLoadtestCommand(root), addReferenceCommand(root), addQualityCommand(root),
        addCompareCommand(root),  addVideoCommand(root)};
    // `bodhi help [cmd]`: the same text as `bodhi [cmd] --help`.
    std::string topic;
    CLI::App* help = root.add_subcommand("help", "print the help of bodhi or of one command");
    help->add_option("command", topic, "a command");
    commands.push_back({help, [&]() -> int {
                            if (topic.empty()) {
                                // root.help() would show the chosen subcommand: help itself.
                                std::fputs(
                                    root.get_formatter()
                                        ->make_help(&root, "bodhi", CLI::AppFormatMode::Normal)
                                        .c_str(),
                                    stdout);
                                return 0;
                            }
                            for (const auto& c : commands)
                                if (c.app->get_name() == topic && c.app != help) {
                                    std::fputs(c.app->help().c_str(), stdout);
                                    return 0;
                                }
                            throw UsageError("no command '" + topic + "'");
                        }});
    root.footer(environmentHelp());
    return runCommandLine(root, commands, argc, argv);
}
