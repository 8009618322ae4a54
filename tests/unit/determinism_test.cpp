#include "test_util.h"

#include <tbb/global_control.h>

#include <gtest/gtest.h>

#include <cstring>

using namespace swirl;

namespace {

// FNV-1a over the bytes of every position and velocity.
std::uint64_t stateHash(const Simulation& sim) {
    std::uint64_t h = 1469598103934665603ULL;
    auto mix = [&](const void* p, std::size_t n) {
        const unsigned char* b = static_cast<const unsigned char*>(p);
        for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
    };
    mix(sim.fluid().get<Vec3>("x").data(), sim.fluid().size() * sizeof(Vec3));
    mix(sim.fluid().get<Vec3>("v").data(), sim.fluid().size() * sizeof(Vec3));
    return h;
}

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
