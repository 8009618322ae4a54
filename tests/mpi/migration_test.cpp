// Migration under a violent flow (issue 19), run by ctest with mpirun on 2 and 4 ranks: the stress suite's water drop
// (tests/stress/water_drop_5m_2d.json: a block falls 5 m onto a pool and splashes at ~10 m/s, so particles cross
// the ranks' cuts by many cells between re-cuts, and the regions are re-cut as the water moves) loses and duplicates
// no particle:
//   - after every step the fluid particle count over all ranks is the scene's;
//   - at every frame (every 0.1 s) the global ids held over all ranks are exactly 0 … N−1, each once.
// Energies are not compared with one process here: after the impact the splash is chaotic, and round-off grown
// through it moves them by percents (measured 2–8 % at 1.4 s); the dam break tests (dam_break_test.cpp) compare
// the physics.
// Prints the counts and the fastest speed on rank 0; exit code 0 when every check passes on every rank.
#include "app/scene/scene.h"
#include "distributed/communicator.h"
#include "distributed/mpi_distribution.h"
#include "mpi_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace swirl;

int main(int argc, char** argv) {
    const Communicator& comm = Communicator::world();
    const std::string file = test::sceneArgument(argc, argv, "mpi_migration_test");
    const auto threads = test::coresPerRank(comm);
    MpiDistribution distribution(comm);
    BuiltScene scene = buildScene(loadScene(file, {}), file, &distribution);
    Simulation& sim = *scene.simulation;
    const double total = sim.totalFluidCount();
    bool countKept = true, idsExact = true;
    long steps = 0;
    double fastest = 0;
    const int frames = int(std::lround(scene.endTime * scene.fps));
    for (int f = 1; f <= frames; ++f) {
        while (sim.time() < f / scene.fps - 1e-12) {
            sim.step(f / scene.fps);
            ++steps;
            countKept &= sim.totalFluidCount() == total;
        }
        fastest = std::max(fastest, sim.diagnostics().maxSpeed);
        const auto& id = sim.fluid().get<std::uint64_t>(MpiDistribution::kIdField);
        std::vector<unsigned char> mine(sim.ownedCount() * 8);
        if (!mine.empty()) std::memcpy(mine.data(), id.data(), mine.size());
        const std::vector<unsigned char> all = comm.allGatherBytes(mine);
        std::vector<std::uint64_t> ids(all.size() / 8);
        if (!ids.empty()) std::memcpy(ids.data(), all.data(), all.size());
        std::sort(ids.begin(), ids.end());
        bool exact = double(ids.size()) == total;
        for (std::size_t k = 0; exact && k < ids.size(); ++k) exact = ids[k] == k;
        idsExact &= exact;
    }
    if (comm.rank() == 0)
        std::printf("%s on %d ranks: %.0f particles, %ld steps to %.2f s, fastest %.2f m/s, imbalance at the last re-cut %.3f\n",
                    file.c_str(), comm.size(), total, steps, sim.time(), fastest, distribution.lastImbalance());
    test::expect(comm, countKept, "the fluid particle count over all ranks is the scene's after every step");
    test::expect(comm, idsExact, "at every frame the ranks hold ids 0 … N−1, each once");
    return test::mpiFailures() == 0 ? 0 : 1;
}
