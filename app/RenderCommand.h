#pragma once
// `bodhi render`: one frame (or several, for timing) from the command line to PNG/JPEG/EXR.
namespace bodhi::app {
int renderCommand(int argc, char** argv);
}
