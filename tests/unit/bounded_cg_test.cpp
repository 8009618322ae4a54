// simulation.pressure.iteration = "bounded_cg" (fluid/dfsph_bounded_cg.cpp) on what it promises over "cg":
// no negative pressure, so no tension that clumps spray into pairs, at close to CG's iteration count.
// The tank is the micropolar energy benchmark under classical SPH (assets/scenes/closed_tank_2d.json,
// transfer 0), where CG's tension was traced (docs/status.md, "spray pairs").
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

using namespace swirl;

namespace {

struct TankRun {
    double lowestKappa = 0;     // over both solves and every step, m²/s²
    int framesWithPair = 0;     // frames (every 0.05 s) with two particles closer than 0.1 of the spacing
    int frames = 0;
    double densityIterations = 0;  // mean per step
    double endTime = 0;
};

double closestPair(const Simulation& sim) {
    const auto& x = sim.fluid().get<Vec3>("x");
    double best = 1e300;
    for (std::size_t i = 0; i < sim.fluid().size(); ++i)
        for (std::size_t j = i + 1; j < sim.fluid().size(); ++j) best = std::min(best, double((x[i] - x[j]).squaredNorm()));
    return std::sqrt(best);
}

// The closed tank under CSPH from a block moving at u0 (m/s), for `seconds`. A run the step guard stops ends
// early (endTime < seconds).
TankRun runTank(const std::string& iteration, double u0, double seconds) {
    BuiltScene scene = test::buildShipped("assets/scenes/closed_tank_2d.json",
                                          {"effects.micropolar.transfer=0", "simulation.pressure.iteration=\"" + iteration + "\"",
                                           "fluid.blocks[0].velocity=[" + std::to_string(u0) + ",0]"});
    Simulation& sim = *scene.simulation;
    TankRun out;
    long iterations = 0;
    const double spacing = sim.settings().spacing();
    try {
        for (int k = 1; k <= int(seconds * 20 + 0.5); ++k) {
            while (sim.time() < k * 0.05 - 1e-9) {
                sim.step(k * 0.05);
                iterations += sim.lastStep().pressureIterations;
                for (const char* field : {"dfsph.kappa", "dfsph.kappa_v"}) {
                    const auto& kappa = sim.fluid().get<Real>(field);
                    for (std::size_t i = 0; i < sim.fluid().size(); ++i)
                        out.lowestKappa = std::min(out.lowestKappa, double(kappa[i]));
                }
            }
            ++out.frames;
            out.framesWithPair += closestPair(sim) < 0.1 * spacing;
        }
    } catch (const std::exception& e) {
        std::printf("stopped: %s\n", e.what());
    }
    out.endTime = sim.time();
    out.densityIterations = double(iterations) / std::max<long>(1, sim.stepCount());
    return out;
}

}  // namespace

// From rest, 3 s: CG gives negative κ (measured −137 m²/s² over eight starts) and a pair closer than 0.1 of the
// spacing in 32–40 of 60 frames; the bounded solve never goes below 0 and has such a pair in 0–7 (Jacobi,
// also κ ≥ 0: 1–4). The test asks for κ ≥ 0, at most half of CG's frames, and at most 1.25× CG's density
// iterations (measured 1.10×: 10.7 against 9.7 per step over the eight starts; Jacobi takes 20.6, 2.1×).
TEST(BoundedCg, NoTensionFewerClumpedPairsAtNearlyCgIterations) {
    const TankRun cg = runTank("cg", 0.0, 3.0), bounded = runTank("bounded_cg", 0.0, 3.0);
    std::printf("measured: lowest kappa cg %.2f, bounded %.2f m^2/s^2; frames with a pair < 0.1 spacing: cg %d/%d, bounded "
                "%d/%d; density iterations per step cg %.2f, bounded %.2f\n",
                cg.lowestKappa, bounded.lowestKappa, cg.framesWithPair, cg.frames, bounded.framesWithPair, bounded.frames,
                cg.densityIterations, bounded.densityIterations);
    ASSERT_NEAR(cg.endTime, 3.0, 1e-9);
    ASSERT_NEAR(bounded.endTime, 3.0, 1e-9);
    EXPECT_LT(cg.lowestKappa, 0.0) << "CG no longer pulls: this test no longer tells the solves apart";
    EXPECT_GE(bounded.lowestKappa, 0.0);
    EXPECT_LE(2 * bounded.framesWithPair, cg.framesWithPair);
    EXPECT_LE(bounded.densityIterations, 1.25 * cg.densityIterations);
}

// The start CG's clumped pair stops (u0 = 2.25 cm/s: the speed guard at 0.52 s, docs/status.md) runs its
// second with the bounded solve.
TEST(BoundedCg, TheStartWhereCgClumpsAPairAndStopsRunsThrough) {
    const TankRun bounded = runTank("bounded_cg", 0.0225, 1.0);
    std::printf("measured: bounded ran to %.3f s, lowest kappa %.2f m^2/s^2\n", bounded.endTime, bounded.lowestKappa);
    EXPECT_NEAR(bounded.endTime, 1.0, 1e-9);
    EXPECT_GE(bounded.lowestKappa, 0.0);
}
