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
    RecordProperty("diffuse_rel_mae", std::to_string(e.diffuseRelMae));
    EXPECT_LT(e.shadowMae, 0.02);
    EXPECT_LT(e.shadowLitButDark, 0.01);
    EXPECT_LT(e.shadowDarkButLit, 0.02);  // light bleeding
    EXPECT_LT(e.aoMae, 0.05);             // GTAO (Crytek SSAO measured 0.066 here)
    EXPECT_LT(e.diffuseRelMae, 0.005);    // irradiance map, ~0.07% here (SH9 measured 1.7%)
    EXPECT_GT(e.finalPsnr, 38.0);
    EXPECT_GT(e.finalSsim, 0.99);
    // The reference's own noise must stay well below what it measures.
    EXPECT_LT(ev.reference().aoStdErrMean, 0.25 * e.aoMae);
    // The irradiance table's own error (mean ~5e-5, max ~3e-3 here) must stay far under the diffuse
    // bound it checks.
    EXPECT_LT(ev.reference().irradianceMeanRelError, 0.001);
    EXPECT_LT(ev.reference().irradianceMaxRelError, 0.01);
}

}  // namespace
}  // namespace bodhi::accuracy
