// Every shipped scene loads, builds and runs a few steps without NaN or leaks (issue: the scenes users run
// first must never be broken), and the generated propeller mesh is watertight with the volume its parts
// add up to.
#include "coupling/mesh.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <filesystem>

using namespace swirl;

namespace {

std::vector<std::string> shippedScenes() {
    std::vector<std::string> out;
    for (const auto& dir : {"assets/scenes", "assets/scenes/bench"})
        for (const auto& e : std::filesystem::directory_iterator(test::sourcePath(dir)))
            if (e.path().extension() == ".json") out.push_back(std::string(dir) + "/" + e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace

class ShippedScene : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedScene, BuildsAndRunsThreeStepsWithoutNanOrLeaks) {
    BuiltScene s = test::buildShipped(GetParam());
    Simulation& sim = *s.simulation;
    for (int k = 0; k < 3; ++k) sim.step();
    const Diagnostics d = sim.diagnostics();
    EXPECT_EQ(d.nonFinite, 0u);
    EXPECT_EQ(d.outsideDomain, 0u);
    EXPECT_LT(d.maxDensityErrorPercent, 50.0);
}

INSTANTIATE_TEST_SUITE_P(Scenes, ShippedScene, ::testing::ValuesIn(shippedScenes()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                             std::string name = info.param;
                             for (char& c : name)
                                 if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                             return name;
                         });

// The shipped propeller: closed, and its volume is the hub cylinder plus three twisted slabs (each blade's
// volume is chord × thickness × span: a twisted rectangle sweeps the same area per unit span), less the
// overlap of the blade roots with the hub (5 % of the hub radius inside it, a sliver).
TEST(PropellerMesh, IsWatertightWithTheVolumeOfItsParts) {
    const TriangleMesh m = loadMesh(test::sourcePath("assets/meshes/propeller.obj"));
    EXPECT_EQ(closednessProblem(m), "");
    const PropellerSettings p{3, 0.3, 0.25, 0.04, 0.06, 0.08, 0.03, 12};
    const double hub = std::sin(2 * M_PI / 32) * 32 / (2 * M_PI) * M_PI * p.hubRadius * p.hubRadius * p.hubLength;
    const double span = 0.5 * p.diameter - 0.95 * p.hubRadius;
    const double blades = p.blades * p.chord * p.thickness * span;
    EXPECT_NEAR(computeMassProperties(m).volume, hub + blades, 0.03 * (hub + blades));
}
