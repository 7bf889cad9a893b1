#pragma once
// The raw floats of a stage for EXR output (inspection, not streaming: read synchronously).
#include "protocol/FrameImage.h"
#include "renderer/gl/Gl.h"

namespace bodhi::render {

/// Fills img.rgba32f (rows top to bottom, RGBA) and its raw size from `raw`, a stage's buffer.
/// The depth stage (a D24S8 or R32F texture) becomes z/w in R and linear view depth in G, with
/// the camera's near and far planes.
void readRawStage(const gl::Texture& raw, protocol::Stage stage, float nearPlane, float farPlane,
                  protocol::StageImage& img);

}  // namespace bodhi::render
