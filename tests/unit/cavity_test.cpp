// Lid-driven cavity at Re = 100 against Ghia, Ghia & Shin, J. Comput. Phys. 48 (1982) 387, Tables I and II
// (assets/reference/ghia1982_table{1,2}_*.csv, copied from the team's shared reference folder).
#include "test_util.h"

#include "app/analysis/sampling.h"

#include <cstdio>
#include <gtest/gtest.h>

using namespace swirl;

namespace {

struct CentrelineErrors {
    ProfileError u, v;
};

// The short version of the validation run (docs/cavity.md): 2,500 particles (r = 1 cm), the shipped scene
// with or without its Cummins–Rudman no-slip ghosts. The profiles are the time average of 9 snapshots over
// t = 8–10 s, when the Re = 100 flow is close to steady: at 50 particles across, one snapshot's profile
// carries particle noise of a few percent of the lid speed (measured with the ghosts: snapshot u L2 between
// 0.034 and 0.062 over t = 8–20 s), so a snapshot test would depend on rounding (build flags, threads).
// With `micropolar`, ν moves into the micropolar model (bounded mode, ν_t = 0.1, the paper's Θ = 2 and η = 0.125).
CentrelineErrors cavityRe100(bool ghosts, bool micropolar = false) {
    Json scene = loadScene(test::sourcePath("assets/scenes/cavity_2d.json"), {"simulation.particle_radius=0.01"});
    if (!ghosts) scene["effects"].erase("no_slip_walls");
    if (micropolar) {
        scene["effects"]["micropolar"] = {{"transfer", 0.1}, {"viscosity", scene["effects"]["viscosity"]["nu"]}};
        scene["effects"].erase("viscosity");
    }
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    const std::string ref = test::sourcePath("assets/reference/");
    const ReferenceProfile uRef = readGhiaProfile(ref + "ghia1982_table1_u_vertical_centerline.csv", 100);
    const ReferenceProfile vRef = readGhiaProfile(ref + "ghia1982_table2_v_horizontal_centerline.csv", 100);
    std::vector<double> uSum(uRef.position.size()), vSum(vRef.position.size());
    const int snapshots = 9;
    for (int k = 0; k < snapshots; ++k) {
        const double t = 8.0 + 0.25 * k;
        while (sim.time() < t) sim.step(t);
        sim.updateNeighborhoods();
        sim.computeDensities();
        const ParticleData data = particleData(sim);
        const auto us = sampleCentreline(data, sim.kernel(), uRef, true, Vec3d::Zero(), 1.0, 1.0);
        const auto vs = sampleCentreline(data, sim.kernel(), vRef, false, Vec3d::Zero(), 1.0, 1.0);
        for (std::size_t q = 0; q < us.size(); ++q) uSum[q] += us[q] / snapshots;
        for (std::size_t q = 0; q < vs.size(); ++q) vSum[q] += vs[q] / snapshots;
    }
    CentrelineErrors e{profileError(uSum, uRef), profileError(vSum, vRef)};
    std::printf("  %s%s: u(x=0.5) L2 %.4f max %.4f;  v(y=0.5) L2 %.4f max %.4f\n", ghosts ? "ghosts" : "wall samples",
                micropolar ? ", micropolar" : "", e.u.l2, e.u.max, e.v.l2, e.v.max);
    return e;
}

}  // namespace

// Measured with the ghosts (time averages, two builds: -O3 and -O2): u L2 0.040–0.043 / max 0.068,
// v L2 0.039 / max 0.083–0.085 of the lid speed; the Akinci wall samples alone u L2 0.074–0.083 / max
// 0.127–0.148, outside the u bounds. The
// bounds are the larger figures plus a third, to catch regressions of the flow pattern and of the wall
// treatment.
TEST(LidDrivenCavity, Re100CentrelinesFollowGhia) {
    const CentrelineErrors g = cavityRe100(true);
    EXPECT_LT(g.u.l2, 0.057);
    EXPECT_LT(g.u.max, 0.091);
    EXPECT_LT(g.v.l2, 0.052);
    EXPECT_LT(g.v.max, 0.113);
    // The primary vortex turns clockwise: u < 0 below the centre.
    EXPECT_LT(g.u.sampled[8], 0);
    // The purpose of the ghosts: the wall samples' friction acts 1.22 r outside the wall and over a kernel
    // support, which thickens the boundary layers and slows the vortex.
    const CentrelineErrors w = cavityRe100(false);
    EXPECT_LT(g.u.l2, w.u.l2);
}

// The bounded micropolar transfer gives back what the numerics dissipate, not what the viscosity does
// (fluid/effects/micropolar.h), so in the closed cavity at Re = 100 it must not undo the viscosity: the centre
// lines stay within the viscous model's bounds above plus a half (measured: u L2 0.047 / max 0.074, v L2 0.039 /
// max 0.081, the viscous model's own 0.043 / 0.068, 0.039 / 0.085). With the viscosity's dissipation back in
// its budget, half of it came back and the vortex was too strong: u L2 0.162 / max 0.286, v L2 0.216 / max 0.311
// (the printed model, which spins the cavity up: 0.76 at 30 s, docs/cavity.md).
TEST(LidDrivenCavity, BoundedMicropolarAtRe100FollowsGhiaLikeTheViscousModel) {
    const CentrelineErrors m = cavityRe100(true, true);
    EXPECT_LT(m.u.l2, 1.5 * 0.057);
    EXPECT_LT(m.u.max, 1.5 * 0.091);
    EXPECT_LT(m.v.l2, 1.5 * 0.052);
    EXPECT_LT(m.v.max, 1.5 * 0.113);
}

// A box full of fluid has no free surface to pin the pressure's near-null modes, and at 25 × 25 particles the
// CG density solve climbed along them: the lid-driven cavity at r = 2 cm left the box at 157 m/s in its second
// step. The solver detects the growing residual, undoes that CG solve and finishes it with Jacobi
// (DfsphSolver::kDivergenceGrowth). Over 2 s the fluid must stay in the box and below 10 m/s (the explosion
// was 157 m/s; the flow's own maximum is the lid speed, 1 m/s), and the fallback must be what happened, so
// that this test fails if the case stops exercising it. The bound is loose on purpose: the case is chaotic
// in its rounding. Measured: 1.14 m/s with 12 fallbacks (Release, -O3), 4.4 m/s with 5 fallbacks in the
// TSan build (-O2, std::thread reductions). The guard stops the explosion, not every spurious kick.
TEST(LidDrivenCavity, CoarseFullBoxSurvivesCgDivergenceByFallingBackToJacobi) {
    Json scene = loadScene(test::sourcePath("assets/scenes/cavity_2d.json"), {"simulation.particle_radius=0.02"});
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    int fallbacks = 0;
    double maxSpeed = 0;
    while (sim.time() < 2.0) {
        sim.step(2.0);
        fallbacks += sim.lastStep().pressureFellBack || sim.lastStep().divergenceFellBack;
        const Diagnostics d = sim.diagnostics();
        maxSpeed = std::max(maxSpeed, d.maxSpeed);
        ASSERT_EQ(d.outsideDomain, 0u) << "step " << sim.stepCount();
    }
    std::printf("  %ld steps, %d CG fallbacks, max speed %.3f m/s\n", sim.stepCount(), fallbacks, maxSpeed);
    EXPECT_GT(fallbacks, 0);
    EXPECT_LT(maxSpeed, 10.0);
}
