#pragma once
// `bodhi reference`, `bodhi quality` and `bodhi compare`: flags here, the work in accuracy/ (accuracy/Commands.h).
#include "accuracy/Reference.h"
#include "app/Cli.h"

namespace bodhi::app {
Command addReferenceCommand(CLI::App& root);
Command addQualityCommand(CLI::App& root);
Command addCompareCommand(CLI::App& root);
/// --ao-rays and --threads of the Embree reference, shared by both.
void addReferenceOptions(CLI::App& app, accuracy::ReferenceOptions& options);
}  // namespace bodhi::app
