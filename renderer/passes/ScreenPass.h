#pragma once
// A full-screen pass written once in GLSL as `vec4 shade(ivec2)` and run either as a compute
// shader or as a fragment shader over one triangle, so the two can be timed against each other
// (docs/benchmarks.md: compute was 10-24x faster per pass on an H100). Owns its output target.
#include <map>
#include <string>
#include <string_view>

#include "renderer/FrameGraph.h"
#include "renderer/gl/Gl.h"

namespace bodhi::render {

class ScreenPass {
public:
    /// outFormat: GL_RGBA16F or GL_RGBA8. flipOut: write rows top-down (for readback).
    ScreenPass(std::string name, std::string file, GLenum outFormat, bool flipOut = false);
    /// A row of the pass table: its name and shader.
    ScreenPass(const PassInfo& row, GLenum outFormat, bool flipOut = false)
        : ScreenPass(std::string(row.name), std::string(row.shader), outFormat, flipOut) {}
    void resize(int width, int height);
    /// Runs the pass over the whole output. Inputs must already be bound at their units. The
    /// compute variant issues no barrier after itself: gl::computeBarrier() before a reader.
    void execute(bool compute);
    const gl::Texture& output() const { return mOut; }
    const std::string& name() const { return mName; }
    /// An int uniform applied to whichever variant runs next.
    void setInt(const std::string& uniform, int value) { mInts[uniform] = value; }

private:
    gl::Program& program(bool compute);

    std::string mName, mFile;
    GLenum mFormat;
    bool mFlip;
    gl::Program mCompute{}, mFragment{};
    gl::Texture mOut{};
    gl::Framebuffer mFbo{};
    gl::VertexArray mVao{};
    std::map<std::string, int> mInts;
};

}  // namespace bodhi::render
