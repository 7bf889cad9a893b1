// Shader variants Mesa llvmpipe cannot build, checked with a second compiler. The compute
// rasteriser's one-pass variant needs GL_NV_shader_atomic_int64, which llvmpipe lacks, so the GL
// tests never compile it; NVIDIA runs it by default. glslang (Debian glslang-tools) parses and
// type-checks it as the GLSL 4.50 the driver is given.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "renderer/passes/ComputeRaster.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;

namespace {
struct Checked {
    int status = -1;  // glslangValidator's exit status; -1 where it is not installed
    std::string log;
};
Checked glslang(const std::string& source, const std::string& name) {
    if (std::system("command -v glslangValidator > /dev/null 2>&1") != 0) return {};
    const auto path = (test::tempDir("glslang") / (name + ".comp")).string();
    std::ofstream(path) << source;
    const std::string cmd = "glslangValidator -S comp " + path + " > " + path + ".log 2>&1";
    Checked c{std::system(cmd.c_str()), {}};
    std::ifstream log(path + ".log");
    c.log.assign(std::istreambuf_iterator<char>(log), {});
    return c;
}
constexpr const char* kNoGlslang = "glslangValidator is not installed (Debian glslang-tools)";
}  // namespace

TEST(ShaderVariants, TheAtomic64ComputeRasterCompilesUnderGlslang) {
    for (const bool small : {true, false}) {
        const std::string src = render::ComputeRaster::atomic64Source(small);
        ASSERT_NE(src.find("GL_NV_shader_atomic_int64"), std::string::npos);
        ASSERT_NE(src.find("uint64_t vis[]"), std::string::npos);
        const auto c = glslang(src, small ? "raster64_small" : "raster64_big");
        if (c.status == -1) GTEST_SKIP() << kNoGlslang;
        EXPECT_EQ(c.status, 0) << c.log;
    }
}

TEST(ShaderVariants, GlslangRejectsABrokenVariant) {
    // The check above means something only if glslang type-checks what it is given: a 64-bit
    // value stored in a 32-bit uint must fail.
    std::string src = render::ComputeRaster::atomic64Source(true);
    const std::string use = "atomicMin(vis[i], (uint64_t(d) << 32) | uint64_t(triId));";
    const auto at = src.find(use);
    ASSERT_NE(at, std::string::npos);
    src.replace(at, use.size(), "uint bad = vis[i];");
    const auto c = glslang(src, "raster64_broken");
    if (c.status == -1) GTEST_SKIP() << kNoGlslang;
    EXPECT_NE(c.status, 0);
    EXPECT_NE(c.log.find("ERROR"), std::string::npos) << c.log;
}
