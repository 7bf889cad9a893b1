#pragma once
// `bodhi video`: H.264 against JPEG on a camera orbit (bytes, SSIM, encode time, NV12 pass).
#include "app/Cli.h"

namespace bodhi::app {
Command addVideoCommand(CLI::App& root);
}  // namespace bodhi::app
