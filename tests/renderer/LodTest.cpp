// Levels of detail: built once per mesh, chosen per view so that triangles stay near a target area
// in pixels and the simplification error projects under half a pixel.
#include <gtest/gtest.h>

#include "renderer/scene/Lod.h"
#include "tests/renderer/TestScenes.h"

using namespace bodhi;

namespace {

scene::Scene sphereScene(int segments, int rings) {
    auto m = test::uvSphere({0, 0, 0}, 1.0f, segments, rings);
    scene::Scene s;
    for (auto p : m.positions) {
        scene::Vertex v{};
        v.position = p;
        v.normal = glm::normalize(p);
        s.vertices.push_back(v);
        s.bounds.add(p);
    }
    s.indices = m.indices;
    s.meshes.push_back({0, static_cast<std::uint32_t>(m.indices.size()), 0, {}});
    return s;
}

}  // namespace

TEST(Lod, LevelsHaveFewerTrianglesAndGrowingError) {
    auto s = sphereScene(256, 128);  // 65k triangles
    const std::size_t full = s.indices.size();
    scene::buildLods(s);
    const auto& lods = s.meshes[0].lods;
    ASSERT_GE(lods.size(), 4u);
    EXPECT_EQ(lods[0].indexCount, full);
    EXPECT_EQ(lods[0].error, 0.0f);
    for (std::size_t l = 1; l < lods.size(); ++l) {
        EXPECT_LT(lods[l].indexCount, lods[l - 1].indexCount * 0.9) << l;
        EXPECT_GE(lods[l].error, lods[l - 1].error) << l;
        EXPECT_LT(lods[l].error, 0.2f) << "a unit sphere's level " << l << " moved too far";
        EXPECT_EQ(lods[l].firstIndex + lods[l].indexCount <= s.indices.size(), true);
        for (std::uint32_t i = 0; i < lods[l].indexCount; ++i)
            ASSERT_LT(s.indices[lods[l].firstIndex + i], s.vertices.size());
    }
}

TEST(Lod, SmallMeshesKeepOneLevel) {
    auto s = sphereScene(16, 8);
    scene::buildLods(s);
    EXPECT_EQ(s.meshes[0].lods.size(), 1u);
}

TEST(Lod, FarMeshesGetCoarserLevelsAndNearOnesFullDetail) {
    auto s = sphereScene(256, 128);
    scene::buildLods(s);
    const auto& m = s.meshes[0];
    // 1080p, 40 degree vertical field of view.
    scene::LodView v{{0, 0, 0}, 540.0f / std::tan(glm::radians(20.0f)), false};
    auto at = [&](float d) { return scene::chooseLod(m, {0, 0, -d}, 1.0f, v, 1.0f); };
    EXPECT_EQ(at(1.01f), 0) << "inside the bounds";
    EXPECT_EQ(at(2.0f), 0) << "65k triangles over a ~700 px disc are already near a pixel each";
    EXPECT_EQ(at(20.0f), 0)
        << "~17k px for 32k front triangles at level 1: still over a pixel each";
    EXPECT_GT(at(60.0f), 0);
    EXPECT_GE(at(200.0f), at(60.0f));
    EXPECT_EQ(scene::chooseLod(m, {0, 0, -200}, 1.0f, v, 0.0f), 0) << "0 pixels: full detail";
    // Whatever level is chosen, its error projects under half a pixel and its triangles are not
    // larger than the target on average.
    for (float d : {3.0f, 10.0f, 30.0f, 100.0f}) {
        int l = at(d);
        float ppu = v.pixelsPerUnit / d;
        EXPECT_LE(m.lods[l].error * ppu, 0.5f) << d;
        if (l > 0) {
            EXPECT_LE(3.14159f * ppu * ppu / (m.lods[l].indexCount / 6.0f), 1.0f) << d;
        }
    }
}
