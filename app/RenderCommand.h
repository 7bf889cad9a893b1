#pragma once
// `bodhi render`: one frame (or several, for timing) from the command line to PNG/JPEG/EXR.
#include "app/Cli.h"

namespace bodhi::app {
Command addRenderCommand(CLI::App& root);
}
