#pragma once
// `bodhi serve`: its flags (from the server's option table), parsed with CLI11; the work in
// server/. A library of its own (bodhi_commands) so the tests and the fake server parse exactly
// what `bodhi` does.
#include <string>

#include "app/Cli.h"
#include "server/Serve.h"
#include "server/ServerConfig.h"

namespace bodhi::app {

/// Adds every server::serveOptions() entry to `app`, each also read from its environment
/// variable (named in the help; flags win).
void addServeOptions(CLI::App& app, server::ServerConfig& config);
Command addServeCommand(CLI::App& root, server::RendererFactory factory);
/// Standalone `serve` (argv[0] is "serve"), for test binaries that serve a fake renderer.
int serveMain(int argc, char** argv, server::RendererFactory factory);
/// Environment, then flags, then finishServeConfig: false with `error` on a bad one; `helpAsked`
/// on --help. argv[0] is "serve".
bool parseServeArgs(int argc, char** argv, server::ServerConfig& config, std::string& error,
                    bool& helpAsked);
std::string serveHelp();

}  // namespace bodhi::app
