#include "test_util.h"
#include "fluid/checksum.h"

#include <tbb/global_control.h>

#include <gtest/gtest.h>

#include <cstring>

using namespace swirl;

namespace {

// FNV-1a over the bytes of every position and velocity.
std::uint64_t stateHash(const Simulation& sim) { return stateChecksum(sim); }

std::uint64_t runSteps(int threads, int steps) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    BuiltScene s = test::buildShipped("assets/scenes/dam_break_2d.json", {"simulation.particle_radius=0.004",
                                                                          "simulation.sort_every=10"});
    for (int i = 0; i < steps; ++i) s.simulation->step();
    return stateHash(*s.simulation);
}

}  // namespace

TEST(Determinism, SameSceneSameThreadsGivesIdenticalState) {
    EXPECT_EQ(runSteps(2, 120), runSteps(2, 120));
}

// Chunked loops and chunk-ordered reductions make the result independent of the thread count too.
TEST(Determinism, ResultDoesNotDependOnThreadCount) {
    EXPECT_EQ(runSteps(1, 120), runSteps(2, 120));
}

// The thread-count independence for every kind of stage that reduces or scatters: the micropolar model
// (its energy budget is a reduction), rigid bodies (per-chunk reaction accumulators, Bullet), no-slip ghosts,
// an emitter and a sink (the store grows and shrinks), the bounded pressure solve, each with 1 and 4 threads (chunks are fixed, so the
// partition must not matter; r = 2.5 mm gives 4,800 particles, 10 chunks). Bit-identical state (stateChecksum
// over x and v) after 120 steps.
namespace {

std::uint64_t runScene(const Json& scene, int threads, int steps) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    BuiltScene s = test::buildFromJson(scene);
    for (int i = 0; i < steps; ++i) s.simulation->step();
    EXPECT_GT(chunkCount(s.simulation->fluid().size()), 8u) << "enough chunks for the partition to matter";
    if (scene["effects"].contains("emitter")) {
        EXPECT_GT(s.simulation->emittedParticles(), 0u);
        EXPECT_GT(s.simulation->removedParticles(), 0u) << "the sink must have taken some";
    }
    return stateChecksum(*s.simulation);
}

Json tank2d(const Json& effects) {
    Json s;
    s["name"] = "determinism";
    s["simulation"] = {{"dimension", 2}, {"particle_radius", 0.0025}, {"sort_every", 10}};
    s["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {0.3, 0.4}}}});
    s["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {0.8, 0.6}}}});
    s["effects"] = effects;
    s["effects"]["gravity"] = {{"g", {0.0, -9.81}}};
    return s;
}

struct DeterminismCase {
    const char* name;
    Json scene;
};

std::vector<DeterminismCase> determinismCases() {
    std::vector<DeterminismCase> c;
    c.push_back({"micropolar_bounded", tank2d({{"micropolar", {{"transfer", 0.3}}}, {"xsph", {{"epsilon", 0.002}}}})});
    Json bodies = tank2d({{"micropolar", {{"transfer", 0.1}, {"body_spin", true}}}});
    bodies["rigid_bodies"] = Json::array(
        {{{"name", "box"}, {"shape", "box"}, {"type", "dynamic"}, {"position", {0.5, 0.3}}, {"size", {0.1, 0.08}}, {"density", 500}},
         {{"name", "paddle"}, {"shape", "box"}, {"type", "motor"}, {"position", {0.15, 0.15}}, {"size", {0.12, 0.03}},
          {"density", 1000}, {"motor", {{"rpm", 60}, {"max_torque", 100}}}}});
    c.push_back({"rigid_bodies", bodies});
    c.push_back({"no_slip_ghosts", tank2d({{"viscosity", {{"nu", 0.001}}}, {"no_slip_walls", Json::object()}})});
    Json open = tank2d(Json::object());
    open["effects"]["emitter"] = {{"centre", {0.05, 0.5}}, {"direction", {1.0, 0.0}}, {"half_size", {0.04, 0.0}}, {"speed", 1.0}};
    open["effects"]["sink"] = {{"min", {0.2, 0.3}}, {"max", {0.35, 0.45}}};  // over the block's top corner
    c.push_back({"emitter_and_sink", open});
    // The bounded CG's active-set rounds decide on reductions (how many were projected or released); the bodies
    // take its implicit coupling path.
    Json bounded = bodies;
    bounded["simulation"]["pressure"] = {{"iteration", "bounded_cg"}};
    c.push_back({"bounded_cg", bounded});
    return c;
}

}  // namespace

class DeterminismAcrossEffects : public ::testing::TestWithParam<DeterminismCase> {};

TEST_P(DeterminismAcrossEffects, ResultDoesNotDependOnThreadCount) {
    EXPECT_EQ(runScene(GetParam().scene, 1, 120), runScene(GetParam().scene, 4, 120));
}

INSTANTIATE_TEST_SUITE_P(Effects, DeterminismAcrossEffects, ::testing::ValuesIn(determinismCases()),
                         [](const auto& info) { return std::string(info.param.name); });
