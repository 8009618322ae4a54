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
