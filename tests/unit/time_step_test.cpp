// The time step's explicit-diffusion limit (fluid/settings.h, TimeStepSettings::viscousFactor).
#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace swirl;

namespace {

// The 0.8 × 0.1 m Stokes channel of no_slip_walls_test.cpp (Re = U H/ν = 1, r = 2.5 mm, 2r = 5 mm,
// ν = 0.01 m²/s) with Δt_max = 5 ms, 20 times what explicit viscosity allows: only the diffusion limit
// keeps the step short. Jacobi pressure, as in that test.
Json stokesChannel(const Json& timeStep) {
    return Json{{"simulation", {{"dimension", 2}, {"particle_radius", 0.0025}, {"end_time", 1.0}, {"fps", 10},
                                {"time_step", timeStep}, {"pressure", {{"iteration", "jacobi"}}}}},
                {"fluid", {{"density", 1000}, {"blocks", {{{"min", {0, 0}}, {"max", {0.8, 0.1}}}}}}},
                {"boundaries", {{{"shape", "box"}, {"min", {0, 0}}, {"max", {0.8, 0.1}}, {"lid_velocity", {0.1, 0}}}}},
                {"effects", {{"viscosity", {{"nu", 0.01}}}}}};
}

}  // namespace

// Δt ≤ C_ν (2r)²/ν, with C_ν = 0.25 by default: 0.25 · 25e-6 / 0.01 = 6.25e-4 s.
TEST(ViscousTimeStep, LimitIsViscousFactorTimesSpacingSquaredOverNu) {
    BuiltScene s = test::buildFromJson(stokesChannel({{"max", 5e-3}}));
    EXPECT_NEAR(s.simulation->diffusionStepLimit(), 6.25e-4, 1e-12);
    BuiltScene t = test::buildFromJson(stokesChannel({{"max", 5e-3}, {"viscous", 0.1}}));
    EXPECT_NEAR(t.simulation->diffusionStepLimit(), 2.5e-4, 1e-12);
    // Micropolar diffuses v with its ν and ω with ζ/Θ: the larger sets the limit (ζ/Θ = 0.04/2 = 0.02).
    Json mp = stokesChannel({{"max", 5e-3}});
    mp["effects"] = {{"micropolar", {{"transfer", 0.0}, {"viscosity", 0.005}, {"rotational_viscosity", 0.04}}}};
    BuiltScene m = test::buildFromJson(mp);
    EXPECT_NEAR(m.simulation->diffusionStepLimit(), 0.25 * 25e-6 / 0.02, 1e-12);
    // No diffusing effect, no limit.
    Json plain = stokesChannel({{"max", 5e-3}});
    plain["effects"] = Json::object();
    EXPECT_TRUE(std::isinf(test::buildFromJson(plain).simulation->diffusionStepLimit()));
}

// Without the limit this channel ran at the CFL step (the lid's 0.1 m/s allows 20 ms, so Δt_max = 5 ms):
// measured with Δt capped by hand, it is stable at 0.3 (2r)²/ν, overshoots the lid speed at 0.38 (the
// largest eigenvalue of the SPH Laplacian on a 2D lattice) and leaves the 5 m/s speed guard's range within
// 116 steps at 0.45 (75 m/s, 750 U). With the limit, every step of 0.2 s at Δt_max = 5 ms is within it, the
// fastest particle stays below 2 U (measured 1.43 U: single-step pressure spikes at the lid's corners, at
// t = 0.07 s and 0.11 s) and the flow ends below U + 5 % (the lid is the fastest thing in a steady flow).
TEST(ViscousTimeStep, LongMaximumStepStaysStableUnderTheDiffusionLimit) {
    BuiltScene s = test::buildFromJson(stokesChannel({{"max", 5e-3}}));
    Simulation& sim = *s.simulation;
    double fastest = 0, longest = 0;
    while (sim.time() < 0.2) {
        sim.step(0.2);
        longest = std::max(longest, sim.dt());
        fastest = std::max(fastest, sim.diagnostics().maxSpeed);
    }
    EXPECT_LE(longest, 6.25e-4 * (1 + 1e-12));
    EXPECT_LT(fastest, 0.2);
    EXPECT_LT(sim.diagnostics().maxSpeed, 0.105);
}

// The CFL step follows every particle that can still interact, and not a lone particle that has left the
// domain: that one falls on for ever (through a basin's floor or over its wall) and would pin the step at
// 0.4 · 2r / |v| for the rest of the run. A block at rest and one particle at 30 m/s, no gravity: inside
// the domain the particle sets Δt = 0.4 · 0.02 / 30 = 2.7e-4 s; moved outside it, Δt is Δt_max again.
TEST(CflTimeStep, FollowsFastParticlesButNotALoneOneOutsideTheDomain) {
    const Json scene{{"simulation", {{"dimension", 2}, {"particle_radius", 0.01}, {"end_time", 1.0}, {"fps", 10},
                                     {"time_step", {{"max", 5e-3}}},
                                     {"domain", {{"min", {-1.0, -1.0}}, {"max", {2.0, 2.0}}}}}},
                     {"fluid", {{"blocks", {{{"min", {0.0, 0.0}}, {"max", {0.2, 0.2}}},
                                            {{"min", {1.5, 1.5}}, {"max", {1.52, 1.52}}, {"velocity", {0.0, -30.0}}}}}}},
                     {"effects", Json::object()}};
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    sim.step();
    EXPECT_NEAR(sim.dt(), 0.4 * 0.02 / 30.0, 1e-6);  // followed inside the domain
    auto& x = sim.fluid().get<Vec3>("x");
    auto& v = sim.fluid().get<Vec3>("v");
    std::size_t fast = 0;  // after the step's Morton sort
    for (std::size_t i = 0; i < x.size(); ++i)
        if (v[i].norm() > 1) fast = i;
    ASSERT_GT(v[fast].norm(), 29.0);
    x[fast] = Vec3(5.0f, 5.0f, 0.0f);
    v[fast] = Vec3(0.0f, -30.0f, 0.0f);
    sim.step();
    EXPECT_DOUBLE_EQ(sim.dt(), 5e-3);  // outside, alone: not followed
}
