// Checkpoints (app/run/checkpoint.h): K steps, a checkpoint, a freshly built scene that restores it and M more
// steps give bit for bit the state of K + M steps without interruption (same thread count), in every fluid
// field, the boundary samples and the rigid bodies. The contract is equality of bytes, so there is no
// tolerance: one ulp anywhere fails.
#include "app/run/checkpoint.h"
#include "coupling/rigid_coupling.h"
#include "test_util.h"

#include <tbb/global_control.h>

#include <gtest/gtest.h>

#include <cstring>
#include <functional>

using namespace swirl;

namespace {

using Build = std::function<BuiltScene()>;

// Fields of `a` and `b` compared byte for byte; every persistent field of both stores.
void expectIdenticalStores(const ParticleStore& a, const ParticleStore& b, const char* which) {
    ASSERT_EQ(a.size(), b.size()) << which << " particle count";
    ASSERT_EQ(a.fieldNames(), b.fieldNames()) << which << " fields";
    int compared = 0;
    for (const std::string& name : a.fieldNames()) {
        const FieldBase* fa = a.find(name);
        const FieldBase* fb = b.find(name);
        if (!fa->persistent()) continue;
        ++compared;
        EXPECT_EQ(0, std::memcmp(fa->rawData(), fb->rawData(), a.size() * fa->elementBytes()))
            << which << " field '" << name << "' differs after the resume";
    }
    EXPECT_GT(compared, 0);
}

struct Outcome {
    BuiltScene straight, resumed;
};

Outcome runBothWays(const Build& build, int k, int m) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    Outcome o;
    o.straight = build();
    for (int i = 0; i < k + m; ++i) o.straight.simulation->step();

    std::string bytes;
    {
        BuiltScene first = build();
        for (int i = 0; i < k; ++i) first.simulation->step();
        CheckpointHeader h;
        h.threads = 2;
        bytes = encodeCheckpoint(h, RunProgress{}, *first.simulation);
    }  // the first run is gone: only the bytes carry over
    o.resumed = build();
    const CheckpointFile f = decodeCheckpoint(bytes, "<memory>");
    EXPECT_EQ(f.step, k);
    restoreSimulation(f, *o.resumed.simulation);
    for (int i = 0; i < m; ++i) o.resumed.simulation->step();
    return o;
}

void expectIdentical(const Outcome& o) {
    const Simulation& a = *o.straight.simulation;
    const Simulation& b = *o.resumed.simulation;
    EXPECT_EQ(a.stepCount(), b.stepCount());
    const SimulationState sa = a.saveState(), sb = b.saveState();
    EXPECT_EQ(std::memcmp(&sa.time, &sb.time, sizeof(double)), 0) << "time";
    EXPECT_EQ(std::memcmp(&sa.dt, &sb.dt, sizeof(double)), 0) << "dt";
    EXPECT_EQ(a.emittedParticles(), b.emittedParticles());
    EXPECT_EQ(a.removedParticles(), b.removedParticles());
    expectIdenticalStores(a.fluid(), b.fluid(), "fluid");
    expectIdenticalStores(a.boundary(), b.boundary(), "boundary");
    for (std::size_t e = 0; e < a.effects().size(); ++e) {
        const std::vector<double> sa = a.effects()[e]->saveState(), sb = b.effects()[e]->saveState();
        ASSERT_EQ(sa.size(), sb.size()) << a.effects()[e]->name() << " state";
        for (std::size_t k = 0; k < sa.size(); ++k)
            if (std::memcmp(&sa[k], &sb[k], sizeof(double)) != 0) {
                ADD_FAILURE() << a.effects()[e]->name() << " state differs at " << k << " of " << sa.size() << ": " << sa[k] << " vs " << sb[k];
                break;
            }
    }
}

}  // namespace

// Micropolar ω, XSPH and viscosity, with a Morton sort (every 10 steps) between checkpoint and end.
TEST(Checkpoint, ResumeIsBitIdenticalWithMicropolarXsphViscosity) {
    const Build build = [] {
        return test::buildShipped("assets/scenes/dam_break_2d.json",
                                  {"simulation.particle_radius=0.005", "simulation.sort_every=10",
                                   "effects.micropolar={\"transfer\": 0.1, \"rotational_viscosity\": 1e-5}",
                                   "effects.viscosity={\"nu\": 1e-4}"});
    };
    const Outcome o = runBothWays(build, 27, 25);
    ASSERT_TRUE(o.straight.simulation->fluid().has("micropolar.omega"));
    expectIdentical(o);
}

// An emitter that keeps adding layers and a sink that keeps removing the block spreading into it.
TEST(Checkpoint, ResumeIsBitIdenticalWithEmitterAndSink) {
    const Build build = [] {
        Json scene;
        scene["name"] = "checkpoint_open_flow";
        scene["simulation"] = {{"dimension", 2}, {"particle_radius", 0.01}, {"end_time", 1.0}};
        scene["fluid"]["blocks"] = Json::array({{{"min", {1.0, 0.0}}, {"max", {1.2, 0.2}}}});
        scene["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {2.0, 1.0}}}});
        scene["effects"]["gravity"] = {{"g", {0.0, -9.81}}};
        scene["effects"]["emitter"] = {{"centre", {0.1, 0.06}}, {"direction", {1.0, 0.0}}, {"half_size", {0.05, 0.0}}, {"speed", 1.0}};
        scene["effects"]["sink"] = {{"min", {1.25, -0.1}}, {"max", {2.1, 1.1}}};
        return test::buildFromJson(scene);
    };
    const int k = 40, m = 40;
    const Outcome o = runBothWays(build, k, m);
    // Both sides of the checkpoint emitted and removed particles (else the test would not test them).
    BuiltScene probe = build();
    for (int i = 0; i < k; ++i) probe.simulation->step();
    ASSERT_GT(probe.simulation->emittedParticles(), 0u);
    ASSERT_GT(o.straight.simulation->emittedParticles(), probe.simulation->emittedParticles());
    ASSERT_GT(o.straight.simulation->removedParticles(), probe.simulation->removedParticles());
    expectIdentical(o);
}

// Dynamic bodies (a floater, a sinker that lands on the floor) and a motor paddle, with Bullet contacts.
TEST(Checkpoint, ResumeIsBitIdenticalWithDynamicRigidBodies) {
    const Build build = [] {
        return test::buildShipped("assets/scenes/floating_bodies_2d.json", {"simulation.particle_radius=0.01"});
    };
    const Outcome o = runBothWays(build, 60, 60);
    expectIdentical(o);
    const auto& a = o.straight.rigid->states();
    const auto& b = o.resumed.rigid->states();
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
        EXPECT_EQ(a[k].centreOfMass, b[k].centreOfMass) << a[k].name;
        EXPECT_EQ(a[k].linearVelocity, b[k].linearVelocity) << a[k].name;
        EXPECT_EQ(a[k].angularVelocity, b[k].angularVelocity) << a[k].name;
        EXPECT_EQ(a[k].orientation.coeffs(), b[k].orientation.coeffs()) << a[k].name;
    }
}

// A checkpoint refuses to restore into a scene with other stores or effects.
TEST(Checkpoint, RestoreIntoAnotherSceneIsRefused) {
    std::string bytes;
    {
        BuiltScene a = test::buildShipped("assets/scenes/dam_break_2d.json", {"simulation.particle_radius=0.008"});
        a.simulation->step();
        bytes = encodeCheckpoint(CheckpointHeader{}, RunProgress{}, *a.simulation);
    }
    BuiltScene b = test::buildShipped("assets/scenes/hydrostatic_2d.json", {"simulation.particle_radius=0.008"});
    const CheckpointFile f = decodeCheckpoint(bytes, "x.swck");
    EXPECT_THROW(restoreSimulation(f, *b.simulation), CheckpointError);
}

// Truncation anywhere and a flipped byte are detected before anything is restored.
TEST(Checkpoint, TruncatedOrCorruptBytesAreRejected) {
    BuiltScene a = test::buildShipped("assets/scenes/hydrostatic_2d.json", {"simulation.particle_radius=0.01"});
    a.simulation->step();
    const std::string bytes = encodeCheckpoint(CheckpointHeader{}, RunProgress{}, *a.simulation);
    for (std::size_t cut : {std::size_t(0), std::size_t(5), std::size_t(20), bytes.size() / 2, bytes.size() - 1})
        EXPECT_THROW(decodeCheckpoint(bytes.substr(0, cut), "x.swck"), CheckpointError) << "cut at " << cut;
    std::string flipped = bytes;
    flipped[bytes.size() / 2] ^= 0x10;
    EXPECT_THROW(decodeCheckpoint(flipped, "x.swck"), CheckpointError);
    EXPECT_NO_THROW(decodeCheckpoint(bytes, "x.swck"));
}

// Bodies in Bullet contact from the first step (two boxes stacked on the floor, beside the water): the
// contact manifolds and their warm-start impulses matter here.
TEST(Checkpoint, ResumeIsBitIdenticalWithBodiesInContact) {
    const Build build = [] {
        const double r = 0.01;
        Json scene;
        scene["name"] = "checkpoint_contact";
        scene["simulation"] = {{"dimension", 2}, {"particle_radius", r}, {"time_step", {{"max", 0.002}}}};
        scene["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {0.4, 0.2}}}});
        scene["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {1.0, 0.6}}}});
        scene["effects"]["gravity"] = {{"g", {0.0, -9.81}}};
        Json lower = {{"name", "lower"}, {"shape", "box"}, {"type", "dynamic"}, {"position", {0.7, 0.04}}, {"size", {0.2, 0.08}}, {"density", 2500}};
        Json upper = {{"name", "upper"}, {"shape", "box"}, {"type", "dynamic"}, {"position", {0.72, 0.12}}, {"size", {0.12, 0.08}}, {"density", 2500}};
        scene["rigid_bodies"] = Json::array({lower, upper});
        return test::buildFromJson(scene);
    };
    const Outcome o = runBothWays(build, 40, 40);
    expectIdentical(o);
    const auto& a = o.straight.rigid->states();
    const auto& b = o.resumed.rigid->states();
    for (std::size_t k = 0; k < a.size(); ++k) {
        EXPECT_EQ(a[k].centreOfMass, b[k].centreOfMass) << a[k].name << " deviation "
                                                        << (a[k].centreOfMass - b[k].centreOfMass).norm() << " m";
        EXPECT_EQ(a[k].linearVelocity, b[k].linearVelocity) << a[k].name << " deviation "
                                                            << (a[k].linearVelocity - b[k].linearVelocity).norm() << " m/s";
    }
}
