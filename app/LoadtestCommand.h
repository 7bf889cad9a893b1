#pragma once
// `bodhi loadtest`: its flags (from loadtest::loadtestFlags), parsed with CLI11; the work in
// loadtest/. Apart from bodhi_commands: clang 14 cannot build the load tester's coroutines, and
// the sanitizer build of the server tests (tools/fuzz.sh) links bodhi_commands.
#include "app/Cli.h"
#include "loadtest/Loadtest.h"

namespace bodhi::app {
void addLoadtestOptions(CLI::App& app, loadtest::Options& options);
Command addLoadtestCommand(CLI::App& root);
/// Standalone `loadtest` (argv[0] is "loadtest").
int loadtestMain(int argc, char** argv);
}  // namespace bodhi::app
