#pragma once
// Small glTF scenes built where each approximation is known to break (docs/accuracy.md, "Where the
// methods fail"), written as .glb so the renderer and the reference load them like any scene.
#include <string>
#include <vector>

#include "accuracy/Evaluation.h"

namespace bodhi::accuracy {

/// "stacked": two slabs stacked over a ground (VSM light bleeding between overlapping occluders).
/// "thin": a row of thin poles and a thin railing (features below a shadow-map texel; AO halos).
/// "grazing": boxes and a ramp lit by a sun 8 degrees above the horizon (long shadows, acne).
const std::vector<std::string>& stressSceneNames();

/// Writes the named scene to `path` (.glb). Throws on an unknown name or a write failure.
void writeStressScene(const std::string& name, const std::string& path);

/// The scene case to sweep: the scene file plus its light (the grazing sun for "grazing").
SceneCase stressSceneCase(const std::string& name, const std::string& path,
                          const core::FrameDesc& base);

}  // namespace bodhi::accuracy
