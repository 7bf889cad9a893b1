#pragma once
// Image files of the accuracy tools: what `bodhi reference` writes (EXR truths, PNG views) and
// what `bodhi compare` reads (8-bit PNG or JPEG display images).
#include <string>

#include "accuracy/Metrics.h"

namespace bodhi::accuracy {

/// Linear float image -> OpenEXR (grey replicated to RGB, alpha 1).
void writeExr(const std::string& path, const Image& img);
/// An 8-bit view for looking at: values clamped to [0, 1], grey replicated to RGB.
void writePng(const std::string& path, const Image& img);
/// A PNG or JPEG file (told by its first bytes, not its name) as RGB in [0, 1], alpha dropped.
/// Throws std::runtime_error naming the file when it is neither or does not decode.
/// jpegQuality > 0: the image as a frame at that JPEG quality (libjpeg-turbo, 4:2:0) decodes, the
/// way a session sends it.
Image readDisplayImage(const std::string& path, int jpegQuality = 0);

}  // namespace bodhi::accuracy
