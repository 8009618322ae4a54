// Lid-driven cavity at Re = 100 against Ghia, Ghia & Shin, J. Comput. Phys. 48 (1982) 387, Tables I and II
// (assets/reference/ghia1982_table{1,2}_*.csv, copied from the team's shared reference folder).
#include "test_util.h"

#include "app/sampling.h"

#include <gtest/gtest.h>

using namespace swirl;

// The short version of the validation run: 2,500 particles (r = 1 cm), 10 s, when the Re = 100 flow is
// close to steady. Measured: u along x = 0.5 has L2 error 0.061 and max 0.109 of the lid speed; the SPH
// profile is the right shape but ~25 % weaker, because the wall layer (the Akinci samples sit 1.22 r
// outside the wall, and the viscous wall drag acts over a kernel support) thickens the boundary layer at
// this resolution. The bounds are the measured values plus a third, to catch regressions of the flow
// pattern; the validation target (README) reports the error at the paper's 12k particles.
TEST(LidDrivenCavity, Re100CentrelinesFollowGhia) {
    BuiltScene s = test::buildShipped("assets/scenes/cavity_2d.json", {"simulation.particle_radius=0.01"});
    Simulation& sim = *s.simulation;
    while (sim.time() < 10.0) sim.step(10.0);
    sim.updateNeighborhoods();
    sim.computeDensities();
    const std::string ref = test::sourcePath("assets/reference/");
    const ParticleData data = particleData(sim);
    const ProfileError u = compareCentreline(data, sim.kernel(),
                                             readGhiaProfile(ref + "ghia1982_table1_u_vertical_centerline.csv", 100),
                                             true, Vec3d::Zero(), 1.0, 1.0);
    const ProfileError v = compareCentreline(data, sim.kernel(),
                                             readGhiaProfile(ref + "ghia1982_table2_v_horizontal_centerline.csv", 100),
                                             false, Vec3d::Zero(), 1.0, 1.0);
    std::printf("  u(x=0.5): L2 %.4f max %.4f;  v(y=0.5): L2 %.4f max %.4f\n", u.l2, u.max, v.l2, v.max);
    EXPECT_LT(u.l2, 0.08);
    EXPECT_LT(u.max, 0.15);
    EXPECT_LT(v.l2, 0.08);
    EXPECT_LT(v.max, 0.15);
    // The primary vortex turns clockwise: u < 0 below the centre, v > 0 left of it, v < 0 right of it.
    EXPECT_LT(u.sampled[8], 0);
}
