// Lid-driven cavity at Re = 100 against Ghia, Ghia & Shin, J. Comput. Phys. 48 (1982) 387, Tables I and II
// (assets/reference/ghia1982_table{1,2}_*.csv, copied from the team's shared reference folder).
#include "test_util.h"

#include "app/sampling.h"

#include <gtest/gtest.h>

using namespace swirl;

// The short version of the validation run (docs/cavity.md): 2,500 particles (r = 1 cm), 10 s, when the
// Re = 100 flow is close to steady, with the shipped scene's Cummins–Rudman no-slip ghosts. Measured: u along
// x = 0.5 L2 0.033 / max 0.071, v along y = 0.5 L2 0.030 / max 0.063 of the lid speed (the Akinci wall
// samples alone gave 0.061 / 0.109 for u: their friction acts 1.22 r outside the wall and over a kernel
// support, which thickens the boundary layer). The bounds are the measured values plus a third, to catch
// regressions of the flow pattern and of the wall treatment (a wall-sample-only run fails the u bounds).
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
    EXPECT_LT(u.l2, 0.045);
    EXPECT_LT(u.max, 0.095);
    EXPECT_LT(v.l2, 0.04);
    EXPECT_LT(v.max, 0.085);
    // The primary vortex turns clockwise: u < 0 below the centre, v > 0 left of it, v < 0 right of it.
    EXPECT_LT(u.sampled[8], 0);
}
