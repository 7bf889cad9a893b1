#pragma once
// Subcommands implemented in accuracy/, dispatched from app/main.cpp.
namespace bodhi::accuracy {
/// `bodhi reference`: trace the Embree reference of one frame, write the truth images as EXR and
/// print each term's error at the given quality.
int referenceCommand(int argc, char** argv);
/// `bodhi quality`: the knob sweep on the default and stress scenes, CSV/JSON, the chart and
/// the quality=auto choice.
int qualityCommand(int argc, char** argv);
}  // namespace bodhi::accuracy
