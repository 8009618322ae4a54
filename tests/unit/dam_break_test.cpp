#include "test_util.h"

#include <gtest/gtest.h>

using namespace swirl;

namespace {

struct DamBreakResult {
    long steps = 0, capped = 0, unreportedMisses = 0;
    double maxEnergyRatio = 0;  // max over steps of E(t)/E(0), E = kinetic + potential above the floor
    std::size_t leaked = 0, nonFinite = 0;
};

// Every step: energy, NaN, leaks (outside the tank, i.e. beyond the walls by more than r).
DamBreakResult runDamBreak(const std::string& scene, const std::vector<std::string>& overrides, double seconds,
                           const Aabb& tank) {
    BuiltScene s = test::buildShipped(scene, overrides);
    Simulation& sim = *s.simulation;
    DamBreakResult r;
    const double e0 = sim.diagnostics().kineticEnergy + sim.diagnostics().potentialEnergy;
    const Aabb inside = tank.expanded(sim.settings().particleRadius);
    while (sim.time() < seconds) {
        sim.step(seconds);
        ++r.steps;
        const StepReport& rep = sim.lastStep();
        if (rep.pressureCapped) ++r.capped;
        if (!rep.pressureCapped && rep.densityErrorPercent > sim.settings().pressure.maxDensityErrorPercent) ++r.unreportedMisses;
        if (!rep.divergenceCapped && rep.divergenceErrorPercent > sim.settings().pressure.maxDivergenceErrorPercent) ++r.unreportedMisses;
        const Diagnostics d = sim.diagnostics();
        r.maxEnergyRatio = std::max(r.maxEnergyRatio, (d.kineticEnergy + d.potentialEnergy) / e0);
        r.nonFinite += d.nonFinite;
    }
    const auto& x = sim.fluid().get<Vec3>("x");
    for (std::size_t i = 0; i < sim.fluid().size(); ++i)
        if (!inside.contains(x[i].cast<double>())) ++r.leaked;
    return r;
}

void expectStableDamBreak(const DamBreakResult& r) {
    EXPECT_EQ(r.nonFinite, 0u);
    EXPECT_EQ(r.leaked, 0u);
    EXPECT_LT(r.maxEnergyRatio, 1.01);
    // The solver reaches its tolerances or says it did not.
    EXPECT_EQ(r.unreportedMisses, 0);
    EXPECT_LT(r.capped, std::max(1L, r.steps / 20));
    std::printf("  %ld steps, %ld capped, max E/E0 = %.5f\n", r.steps, r.capped, r.maxEnergyRatio);
}

}  // namespace

TEST(DamBreak, StaysInTankWithoutNaNOrEnergyGainIn2D) {
    const Aabb tank{{0, 0, -1}, {0.584, 0.584, 1}};
    expectStableDamBreak(runDamBreak("assets/scenes/dam_break_2d.json", {"simulation.particle_radius=0.004"}, 1.0, tank));
}

TEST(DamBreak, StaysInTankWithoutNaNOrEnergyGainIn3D) {
    // The demo tank at a coarse resolution (about 3k particles), through the first impact on the far wall.
    const Aabb tank{{-0.8, 0, -0.3}, {0.8, 1.0, 0.3}};
    expectStableDamBreak(runDamBreak("assets/scenes/dam_break_3d.json", {"simulation.particle_radius=0.02"}, 0.8, tank));
}

// The shipped scene at its own resolution (r = 2 mm: a column 73 particles deep), through the first 0.1 s of
// the collapse. With Δt_max = 5 ms it blew up in its first steps (E = 3.3 E0 at t = 0.033 s, found by
// `swirl study accuracy`); the scene caps the step at 2 ms. Energy can only fall (dissipation), so 1 %
// above E0 is a blow-up, not noise.
TEST(DamBreak, ShippedResolutionCollapsesWithoutEnergyGainIn2D) {
    BuiltScene s = test::buildShipped("assets/scenes/dam_break_2d.json");
    Simulation& sim = *s.simulation;
    const double e0 = sim.diagnostics().kineticEnergy + sim.diagnostics().potentialEnergy;
    double worst = 0;
    while (sim.time() < 0.1) {
        sim.step(0.1);
        const Diagnostics d = sim.diagnostics();
        worst = std::max(worst, (d.kineticEnergy + d.potentialEnergy) / e0);
    }
    std::printf("  max E/E0 = %.5f over %ld steps\n", worst, sim.stepCount());
    EXPECT_LT(worst, 1.01);
}
