#include "test_util.h"

#include "fluid/particle_store.h"

#include <gtest/gtest.h>

using namespace swirl;

TEST(ParticleStore, PermuteReordersEveryPersistentFieldTogether) {
    ParticleStore s;
    auto& x = s.add<Vec3>("x");
    auto& m = s.add<Real>("m");
    auto& scratch = s.addScratch<Real>("scratch");
    s.resize(5);
    for (int i = 0; i < 5; ++i) {
        x[i] = Vec3(Real(i), 0, 0);
        m[i] = Real(10 * i);
        scratch[i] = Real(100 * i);
    }
    s.permute({4, 2, 0, 1, 3});
    const int expected[] = {4, 2, 0, 1, 3};
    for (int k = 0; k < 5; ++k) {
        EXPECT_EQ(x[k][0], expected[k]);
        EXPECT_EQ(m[k], 10 * expected[k]);
        EXPECT_EQ(scratch[k], 100 * k);  // scratch is not carried along
    }
}

TEST(ParticleStore, FieldTypeMismatchIsAnError) {
    ParticleStore s;
    s.add<Real>("a");
    EXPECT_THROW(s.add<Vec3>("a"), std::logic_error);
    EXPECT_THROW(s.get<Vec3>("a"), std::logic_error);
    EXPECT_THROW(s.get<Real>("b"), std::logic_error);
}

// An effect the scene does not name registers no field and adds no stage.
TEST(EffectComposition, UnnamedEffectCostsNoFieldAndNoStage) {
    BuiltScene plain = test::buildShipped("assets/scenes/dam_break_2d.json", {"effects={\"gravity\":{}}"});
    BuiltScene smooth = test::buildShipped("assets/scenes/dam_break_2d.json");
    EXPECT_FALSE(plain.simulation->fluid().has("xsph.dv"));
    EXPECT_TRUE(smooth.simulation->fluid().has("xsph.dv"));
    auto stageNames = [](const Simulation& sim) {
        std::vector<std::string> n;
        for (auto& st : sim.timer().stages()) n.push_back(st.name);
        return n;
    };
    const auto a = stageNames(*plain.simulation), b = stageNames(*smooth.simulation);
    EXPECT_EQ(std::count(a.begin(), a.end(), "xsph"), 0);
    EXPECT_EQ(std::count(b.begin(), b.end(), "xsph"), 1);
    EXPECT_LT(plain.simulation->memoryBytes(), smooth.simulation->memoryBytes());
}
