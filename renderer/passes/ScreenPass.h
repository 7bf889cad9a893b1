#pragma once
// A full-screen pass written once in GLSL as `vec4 shade(ivec2)` and run either as a compute
// shader or as a fragment shader over one triangle, so the two can be timed against each other
// (docs/benchmarks.md). Writes the target the pipeline allocated for its row's one write.
#include <map>
#include <string>

#include "renderer/PassContext.h"
#include "renderer/gl/Gl.h"

namespace bodhi::render {

class ScreenPass : public RecordedPass {
public:
    /// The pass of a row whose recorder is Recorder::Screen: its shader, and the format and
    /// orientation of its one write (resourceInfo).
    explicit ScreenPass(const PassInfo& row);
    /// Runs the pass over the whole of ctx.target. Inputs must already be bound at their units.
    /// The compute variant issues no barrier after itself: the pipeline orders passes.
    void record(const PassContext& ctx) override;
    /// An int uniform applied to whichever variant runs next.
    void setInt(const std::string& uniform, int value) { mInts[uniform] = value; }

private:
    gl::Program& program(bool compute);

    std::string mName, mFile;
    Format mFormat;
    bool mTopDown;
    gl::Program mCompute{}, mFragment{};
    gl::VertexArray mVao{};
    std::map<std::string, int> mInts;
};

}  // namespace bodhi::render
