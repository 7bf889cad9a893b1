#pragma once

namespace bodhi::app {
/// `bodhi bench`: baseline vs fast path, per-pass GPU table, JSON and SVG chart.
int benchCommand(int argc, char** argv);
}  // namespace bodhi::app
