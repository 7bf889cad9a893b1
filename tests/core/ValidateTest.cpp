// core::validate against the knob table (core/Knobs.h): each range is enforced at its edge and
// names the field by its path, built in code (no JSON: core links nothing).
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "core/Knobs.h"
#include "core/Validate.h"

using namespace bodhi::core;

TEST(Validate, RejectsEachKnobJustOutsideItsRangeByItsPath) {
    for (const auto& k : kQualityKnobs) {
        if (k.kind() == QualityKnob::Kind::Bool) continue;
        FrameDesc d;
        const double step = k.kind() == QualityKnob::Kind::Float ? 1e-3 : 1;
        k.set(d.quality, k.range.hi + step);
        try {
            validate(d);
            ADD_FAILURE() << k.wire << " above its range was accepted";
        } catch (const ValidationError& e) {
            EXPECT_EQ(e.field, "quality." + std::string(k.wire));
        }
        k.set(d.quality, k.range.hi);
        if (!k.range.hiOpen) {
            EXPECT_NO_THROW(validate(d)) << k.wire << " at its maximum";
        }
    }
}

TEST(Validate, RejectsEachFieldJustOutsideItsRange) {
    struct Case {
        const FieldRange& f;
        void (*set)(FrameDesc&, double);
    };
    const Case cases[] = {
        {field::kWidth, [](FrameDesc& d, double v) { d.width = int(v); }},
        {field::kFovDeg,
         [](FrameDesc& d, double v) { d.camera = Camera{}, d.camera->fovDeg = float(v); }},
        {field::kExposure, [](FrameDesc& d, double v) { d.exposure = float(v); }},
        {field::kJpegQuality, [](FrameDesc& d, double v) { d.jpegQuality = int(v); }},
        {field::kPointLightCount, [](FrameDesc& d, double v) { d.pointLights.count = int(v); }},
    };
    for (const auto& c : cases) {
        FrameDesc d;
        c.set(d, c.f.range.hi + (c.f.range.hiOpen ? 0 : 1));
        try {
            validate(d);
            ADD_FAILURE() << c.f.path << " past its maximum was accepted";
        } catch (const ValidationError& e) {
            EXPECT_EQ(e.field, c.f.path);
            EXPECT_NE(std::string(e.what()).find(describe(c.f.range)), std::string::npos)
                << e.what();
        }
    }
}

TEST(Validate, SupersampledSizeMustBeAFrameSizeToo) {
    FrameDesc d;
    d.width = 4096;
    d.height = 16;
    d.quality.supersample = 2;
    EXPECT_NO_THROW(validate(d));
    d.width = 4097;
    try {
        validate(d);
        FAIL();
    } catch (const ValidationError& e) {
        EXPECT_EQ(e.field, "quality.supersample");
    }
    d.width = 16;
    d.height = 3000;
    d.quality.supersample = 3;
    EXPECT_THROW(validate(d), ValidationError);
}

TEST(Validate, CatchesNanAndInfBuiltInCode) {
    FrameDesc d;
    d.exposure = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(validate(d), ValidationError);
    d = FrameDesc{};
    d.camera = Camera{};
    d.camera->eye[2] = std::numeric_limits<float>::infinity();
    try {
        validate(d);
        FAIL();
    } catch (const ValidationError& e) {
        EXPECT_EQ(e.field, "camera.eye[2]");
    }
    d = FrameDesc{};
    d.quality.minVariance = -std::numeric_limits<float>::infinity();
    EXPECT_THROW(validate(d), ValidationError);
    EXPECT_NO_THROW(validate(FrameDesc{}));
}
