// Regression guard: at default quality each term's error on the default scene stays under the
// thresholds of docs/accuracy.md. Small frame and few AO rays so it runs in seconds on llvmpipe;
// the thresholds leave room over what this frame measures (see the doc) for driver variation,
// and fail when a stage regresses by a visible amount.
#include <gtest/gtest.h>

#include "accuracy/Evaluation.h"

namespace bodhi::accuracy {
namespace {

TEST(AccuracyRegression, DefaultSceneErrorsStayUnderThresholds) {
    render::RendererOptions opts;
    opts.log = false;
    render::Renderer renderer(opts);
    SceneCase sc;
    sc.name = "default";
    sc.desc.width = 160;
    sc.desc.height = 90;
    ReferenceOptions ro;
    ro.aoRays = 256;  // its noise must stay under a quarter of GTAO's ~0.027 error here
    ro.progress = false;
    Evaluator ev(renderer, sc, render::resolveAssetDir(""), ro);
    TermErrors e = ev.score(ev.render(sc.desc), sc.desc.quality.ssaoRadius);
    RecordProperty("shadow_mae", std::to_string(e.shadowMae));
    EXPECT_LT(e.shadowMae, 0.02);
    EXPECT_LT(e.shadowLitButDark, 0.01);
    EXPECT_LT(e.shadowDarkButLit, 0.02);  // light bleeding
    EXPECT_LT(e.aoMae, 0.05);             // GTAO (Crytek SSAO measured 0.066 here)
    EXPECT_LT(e.diffuseRelMae, 0.03);
    EXPECT_GT(e.finalPsnr, 38.0);
    EXPECT_GT(e.finalSsim, 0.99);
    // The reference's own noise must stay well below what it measures.
    EXPECT_LT(ev.reference().aoStdErrMean, 0.25 * e.aoMae);
    EXPECT_LT(ev.reference().irradianceMaxRelError, 0.02);
    // Both shadow filters meet issue 13's shadow bound, at most 0.5 % of the sun-facing pixels
    // misclassified against the ray-traced visibility (in this test, not one of its own: ctest
    // runs each test in its own process, and the reference is the expensive part).
    for (auto filter : {protocol::ShadowFilter::Vsm, protocol::ShadowFilter::Evsm}) {
        protocol::FrameDesc d = sc.desc;
        d.quality.shadowFilter = filter;
        const TermErrors s = ev.score(ev.render(d), d.quality.ssaoRadius);
        const std::string name = filter == protocol::ShadowFilter::Vsm ? "vsm" : "evsm";
        RecordProperty(name + "_shadow_mae", std::to_string(s.shadowMae));
        EXPECT_LT(s.shadowMae, 0.005) << name;
        EXPECT_LE(s.shadowLitButDark + s.shadowDarkButLit, 0.005) << name;
    }
}

}  // namespace
}  // namespace bodhi::accuracy
