// quality=auto's rule on a hand-made sweep, and the CSV round trip it can be fed from.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "accuracy/AutoQuality.h"

namespace bodhi::accuracy {
namespace {

SweepRow row(const std::string& knob, double value, double ms, double shadowMae, double aoMae) {
    SweepRow r;
    r.scene = "s";
    r.knob = knob;
    r.value = value;
    if (knob == "shadow_map_size") r.quality.shadowMapSize = int(value);
    if (knob == "ssao_samples") r.quality.ssaoSamples = int(value);
    if (knob == "ssao_radius") r.quality.ssaoRadius = float(value);
    r.costMs = r.gpuMs = ms;
    r.errors.shadowMae = shadowMae;
    r.errors.aoMae = aoMae;
    r.errors.finalPsnr = 40;
    r.errors.finalSsim = 0.99;
    return r;
}

std::vector<SweepRow> sweep() {
    return {row("default", 0, 100, 0.01, 0.05),
            row("shadow_map_size", 512, 60, 0.08, 0.05),   // cheapest, too inaccurate
            row("shadow_map_size", 1024, 70, 0.03, 0.05),  // cheapest that passes
            row("shadow_map_size", 4096, 100, 0.01, 0.05),
            row("ssao_samples", 4, 90, 0.01, 0.2),
            row("ssao_samples", 10, 100, 0.01, 0.05),
            row("ssao_radius", 0.15, 80, 0.01, 0.01)};  // cheaper and better, but changes the look
}

TEST(AutoQuality, PicksTheCheapestPassingValueOfEachKnob) {
    ErrorTarget t;
    t.shadowMae = 0.05;
    t.aoMae = 0.08;
    AutoChoice c = autoQuality(t, sweep());
    EXPECT_TRUE(c.metAll);
    EXPECT_EQ(c.quality.shadowMapSize, 1024);
    // 10 samples pass but cost what the start does: no saving, so the start (16) stays.
    EXPECT_EQ(c.quality.ssaoSamples, core::Quality{}.ssaoSamples);
    EXPECT_FLOAT_EQ(c.quality.ssaoRadius, core::Quality{}.ssaoRadius);  // never traded
    EXPECT_NEAR(c.predictedCostMs, 70.0, 1e-9);  // 100 - (100 - 70) saved on the shadow map
}

TEST(AutoQuality, ASavingInsideTheTimerNoiseIsNoSaving) {
    // The start setting timed four times over (each knob's sweep renders it again): 99-102 ms,
    // median 100.5, median absolute deviation 1, so savings against 100.5 ms must beat
    // 3 x 1.4826 = 4.45 ms.
    const int startMap = core::Quality{}.shadowMapSize;
    const int startSamples = core::Quality{}.ssaoSamples;
    std::vector<SweepRow> rows = {row("default", 0, 100, 0.01, 0.05),
                                  row("shadow_map_size", startMap, 101, 0.01, 0.05),
                                  row("shadow_map_size", 2048, 97, 0.02, 0.05),  // inside
                                  row("ssao_samples", startSamples, 99, 0.01, 0.05),
                                  row("ssao_samples", 8, 90, 0.01, 0.06),  // outside
                                  row("ssao_radius", 0.35, 102, 0.01, 0.05),
                                  row("ssao_radius", 0.5, 100, 0.01, 0.05)};
    const StartCost start = startCost(rows);
    EXPECT_EQ(start.rows, 4);
    EXPECT_NEAR(start.medianMs, 100.5, 1e-9);
    EXPECT_NEAR(start.noiseMs, 3 * 1.4826, 1e-9);
    ErrorTarget t;
    t.shadowMae = 0.05;
    t.aoMae = 0.08;
    AutoChoice c = autoQuality(t, rows);
    EXPECT_NEAR(c.costNoiseMs, 3 * 1.4826, 1e-9);
    EXPECT_EQ(c.quality.shadowMapSize, startMap);  // 4 ms is noise
    EXPECT_EQ(c.quality.ssaoSamples, 8);           // 9 ms is not
    EXPECT_NEAR(c.predictedCostMs, 100.5 - 10.5, 1e-9);
    // With the start failing the target, the cheapest passing value is taken, noise or not.
    t.shadowMae = 0.005;
    rows[1].errors.shadowMae = 0.01;
    rows[2].errors.shadowMae = 0.004;
    EXPECT_EQ(autoQuality(t, rows).quality.shadowMapSize, 2048);
}

TEST(AutoQuality, FlagsAKnobWithNoPassingValue) {
    ErrorTarget t;
    t.shadowMae = 0.001;  // nothing reaches it
    AutoChoice c = autoQuality(t, sweep());
    EXPECT_FALSE(c.metAll);
    EXPECT_EQ(c.quality.shadowMapSize, core::Quality{}.shadowMapSize);  // kept the start
}

TEST(AutoQuality, LooserTargetsNeverCostMore) {
    ErrorTarget tight, loose;
    tight.shadowMae = 0.02;
    loose.shadowMae = 0.1;
    loose.aoMae = tight.aoMae = 0.3;
    EXPECT_LE(autoQuality(loose, sweep()).predictedCostMs,
              autoQuality(tight, sweep()).predictedCostMs);
}

TEST(AutoQuality, NeverChoosesAKnobScoredAfterAHistory) {
    // A render_scale row that is cheaper and better than every other: scored after a history,
    // which a REST frame (what quality=auto also serves) never has, so it is kept.
    ErrorTarget t;
    t.shadowMae = 0.05;
    t.aoMae = 0.08;
    std::vector<SweepRow> rows = sweep();
    SweepRow scaled = row("render_scale", 0.5, 20, 0.001, 0.001);
    scaled.quality.temporal = core::Temporal::Taa;
    scaled.quality.renderScale = 0.5f;
    rows.push_back(scaled);
    const AutoChoice c = autoQuality(t, rows);
    EXPECT_EQ(c.quality.temporal, core::Quality{}.temporal);  // the default, not the row's taa
    EXPECT_FLOAT_EQ(c.quality.renderScale, 1.0f);
    EXPECT_EQ(c.quality.shadowMapSize, 1024);  // the other knobs are still chosen
}

TEST(AutoQuality, ACsvWrittenBeforeAKnobWasSweptStillReads) {
    // The columns are found by name: drop the temporal and render_scale columns from a CSV and
    // the rows read back with those knobs at their defaults; an unknown column is refused.
    auto path = (std::filesystem::temp_directory_path() / "bodhi_auto_old.csv").string();
    writeCsv(path, sweep());
    std::vector<std::vector<std::string>> table;
    {
        std::ifstream in(path);
        for (std::string line; std::getline(in, line);) {
            std::vector<std::string> cells;
            std::stringstream ss(line);
            for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
            table.push_back(cells);
        }
    }
    std::vector<std::size_t> drop;
    for (std::size_t c = 0; c < table[0].size(); ++c)
        if (table[0][c] == "temporal" || table[0][c] == "render_scale") drop.push_back(c);
    ASSERT_EQ(drop.size(), 2u);
    const auto write = [&](const std::string& extraHeader) {
        std::ofstream out(path);
        for (std::size_t r = 0; r < table.size(); ++r) {
            std::string line;
            for (std::size_t c = 0; c < table[r].size(); ++c)
                if (std::find(drop.begin(), drop.end(), c) == drop.end())
                    line += (line.empty() ? "" : ",") + table[r][c];
            if (!extraHeader.empty()) line += "," + (r == 0 ? extraHeader : std::string("1"));
            out << line << "\n";
        }
    };
    write("");
    const auto back = readCsv(path);
    ASSERT_EQ(back.size(), sweep().size());
    EXPECT_EQ(back[2].quality.shadowMapSize, 1024);
    EXPECT_EQ(back[2].quality.temporal, core::Quality{}.temporal);
    write("not_a_knob");
    EXPECT_THROW(readCsv(path), std::runtime_error);
    std::remove(path.c_str());
}

TEST(AutoQuality, CsvRoundTripKeepsEveryField) {
    auto rows = sweep();
    rows[1].errors.diffuseRelMae = 0.0125;
    rows[1].errors.finalFlip = 0.0625;
    rows[1].cpuMs = 12.5;
    rows[1].jpegQuality = 60;
    auto path = (std::filesystem::temp_directory_path() / "bodhi_auto_test.csv").string();
    writeCsv(path, rows);
    auto back = readCsv(path);
    std::remove(path.c_str());
    ASSERT_EQ(back.size(), rows.size());
    EXPECT_EQ(back[1].knob, "shadow_map_size");
    EXPECT_EQ(back[1].quality.shadowMapSize, 512);
    EXPECT_EQ(back[1].jpegQuality, 60);
    EXPECT_NEAR(back[1].cpuMs, 12.5, 1e-3);
    EXPECT_NEAR(back[1].errors.diffuseRelMae, 0.0125, 1e-6);
    EXPECT_NEAR(back[1].errors.finalFlip, 0.0625, 1e-6);
    EXPECT_NEAR(back[6].quality.ssaoRadius, 0.15f, 1e-6);
}

}  // namespace
}  // namespace bodhi::accuracy

namespace bodhi::accuracy {
namespace {

TEST(AutoQuality, CheckedChoiceRevertsTheWorstKnobWhenTheCombinationMisses) {
    // Alone, each cheap setting passes; together (as the fake measurement says) the shadow
    // term misses until the shadow map goes back to its start.
    ErrorTarget t;
    t.shadowMae = 0.05;
    t.aoMae = 0.08;
    int calls = 0;
    SweepRow measured;
    AutoChoice c = autoQualityChecked(
        t, sweep(), "s",
        [&](const AutoChoice& ch) {
            ++calls;
            SweepRow r;
            r.errors.finalPsnr = 40;
            r.errors.finalSsim = 0.99;
            r.errors.shadowMae = ch.quality.shadowMapSize < 4096 ? 0.06 : 0.01;
            return r;
        },
        measured);
    EXPECT_EQ(calls, 2);
    EXPECT_EQ(c.quality.shadowMapSize, core::Quality{}.shadowMapSize);
    EXPECT_TRUE(meets(measured.errors, t));
}

}  // namespace
}  // namespace bodhi::accuracy
