#pragma once
// `bodhi bench`: baseline vs fast path, per-pass GPU table, JSON and SVG chart.
#include "app/Cli.h"

namespace bodhi::app {
Command addBenchCommand(CLI::App& root);
}  // namespace bodhi::app
