// Open flows: an emitter adds water at the volume rate U · area on the 2r lattice, a sink removes what
// enters its box, and the particle count balances exactly. The inflow runs along the floor (a jet falling
// from a height splashes back over the emitter, which then waits rather than overlap the splash).
#include "test_util.h"

#include <gtest/gtest.h>

using namespace swirl;

TEST(Emitter, InflowRateIsSpeedTimesAreaAndSinkCountsBalance2d) {
    const double r = 0.01, U = 1.0, halfWidth = 0.05;
    Json scene;
    scene["name"] = "emitter_test";
    scene["simulation"] = {{"dimension", 2}, {"particle_radius", r}, {"end_time", 1.0}};
    scene["fluid"]["blocks"] = Json::array({{{"min", {1.0, 0.0}}, {"max", {1.2, 0.1}}}});
    scene["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {2.0, 1.0}}}});
    scene["effects"]["gravity"] = {{"g", {0.0, -9.81}}};
    scene["effects"]["emitter"] = {{"centre", {0.1, 0.06}}, {"direction", {1.0, 0.0}}, {"half_size", {halfWidth, 0.0}}, {"speed", U}};
    scene["effects"]["sink"] = {{"min", {1.7, -0.1}}, {"max", {2.1, 1.1}}};
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    const std::size_t n0 = sim.fluid().size();
    const double T = 1.0;
    while (sim.time() < T - 1e-9) sim.step(T);
    // Layers of 2·halfWidth/2r particles every 2r/U seconds, one at t = 0: U T / 2r + 1 layers.
    const double perLayer = 2 * halfWidth / (2 * r);
    const double expectedLayers = U * T / (2 * r) + 1;
    EXPECT_NEAR(double(sim.emittedParticles()), expectedLayers * perLayer, perLayer);
    EXPECT_GT(sim.removedParticles(), 0u);  // the jet reached the sink
    EXPECT_EQ(sim.fluid().size(), n0 + sim.emittedParticles() - sim.removedParticles());
    const Diagnostics d = sim.diagnostics();
    EXPECT_EQ(d.nonFinite, 0u);
    EXPECT_EQ(d.outsideDomain, 0u);
}
