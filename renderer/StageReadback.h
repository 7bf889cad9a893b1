#pragma once
// The raw floats of a stage for EXR output (inspection, not streaming: read synchronously).
#include "core/FrameImage.h"
#include "renderer/gl/Gl.h"

namespace bodhi::render {

/// Fills img.rgba32f (rows top to bottom, RGBA) and its raw size from `raw`, a stage's buffer.
/// The depth stage (a D24S8 or R32F texture) becomes z/w in R and linear view depth in G, with
/// the camera's near and far planes. A buffer rendered at `supersample` x the image's size
/// (img.width, img.height) comes back at the image's size: colour stages box-filtered, depth and
/// normals the sample nearest each pixel's centre (an average across a silhouette is no depth,
/// and of normals no unit vector).
void readRawStage(const gl::Texture& raw, core::Stage stage, float nearPlane, float farPlane,
                  core::StageImage& img, int supersample = 1);

}  // namespace bodhi::render
