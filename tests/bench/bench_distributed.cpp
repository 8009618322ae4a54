// A scene stepped on MPI ranks (issue 19, docs/scale-out.md): ms per step, where each rank's time in MPI went,
// halo bytes per step. Run it under mpirun; one rank is the baseline (the same code path as alone, plus the
// exchange). Only what runs distributed today: gravity and static walls (the 118k bench is such a scene).
//   mpirun -np N bench_distributed [SCENE] [--threads K] [--end-time T] [--skip-steps S] [--set path=value ...]
// K: TBB threads per rank (default: the cores over the ranks).
#include "app/scene/scene.h"
#include "distributed/communicator.h"
#include "distributed/mpi_distribution.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

using namespace swirl;

int main(int argc, char** argv) {
    const Communicator& comm = Communicator::world();
    std::string scenePath = std::string(SWIRL_SOURCE_DIR) + "/assets/scenes/bench/dam_break_118k.json";
    int threads = std::max(1, tbb::info::default_concurrency() / comm.size());
    double endTime = -1;
    long skipSteps = 5;
    std::vector<std::string> overrides;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--end-time") && i + 1 < argc) endTime = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--skip-steps") && i + 1 < argc) skipSteps = std::atol(argv[++i]);
        else if (!std::strcmp(argv[i], "--set") && i + 1 < argc) overrides.push_back(argv[++i]);
        else scenePath = argv[i];
    }
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    try {
        MpiDistribution distribution(comm);
        BuiltScene scene = buildScene(loadScene(scenePath, overrides), scenePath, &distribution);
        Simulation& sim = *scene.simulation;
        const double end = endTime >= 0 ? endTime : scene.endTime;
        for (long k = 0; k < skipSteps && sim.time() < end - 1e-12; ++k) sim.step(end);
        distribution.resetTraffic();
        long steps = 0, iterations = 0;
        const auto t0 = std::chrono::steady_clock::now();
        while (sim.time() < end - 1e-12) {
            sim.step(end);
            ++steps;
            iterations += sim.lastStep().pressureIterations;
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const auto& t = distribution.traffic();
        const std::vector<std::uint64_t> owned = comm.allGather(sim.ownedCount());
        const std::vector<std::uint64_t> halo = comm.allGather(sim.fluid().size() - sim.ownedCount());
        const std::vector<std::uint64_t> bytes = comm.allGather(t.haloBytes);
        // Each rank's MPI seconds, as microseconds (integers for the gather).
        const std::vector<std::uint64_t> mpiMicros = comm.allGather(std::uint64_t(t.seconds() * 1e6));
        const std::vector<std::uint64_t> refreshMicros = comm.allGather(std::uint64_t(t.refreshSeconds * 1e6));
        const std::vector<std::uint64_t> migrateMicros = comm.allGather(std::uint64_t(t.migrateSeconds * 1e6));
        const std::vector<std::uint64_t> haloMicros = comm.allGather(std::uint64_t(t.haloSeconds * 1e6));
        const std::vector<std::uint64_t> reduceMicros = comm.allGather(std::uint64_t(t.reduceSeconds * 1e6));
        if (comm.rank() == 0) {
            const double n = sim.totalFluidCount(), s = double(std::max(1L, steps));
            std::printf("scene %s, %d ranks x %d threads, %.0f fluid particles, %ld steps timed (t = %.3f s), "
                        "%.2f density iterations per step\n",
                        scenePath.c_str(), comm.size(), threads, n, steps, sim.time(), double(iterations) / s);
            std::printf("ms per step %.2f, us per particle-step %.3f\n", 1e3 * wall / s, 1e6 * wall / s / n);
            for (int r = 0; r < comm.size(); ++r)
                std::printf("  rank %d: %llu owned, %llu halo; in MPI %.2f ms per step (migration %.2f, halo %.2f, refreshes "
                            "%.2f, reductions %.2f), %.1f %% of the step; halo %.2f MB per step sent\n",
                            r, (unsigned long long)owned[std::size_t(r)], (unsigned long long)halo[std::size_t(r)],
                            1e-3 * double(mpiMicros[std::size_t(r)]) / s, 1e-3 * double(migrateMicros[std::size_t(r)]) / s,
                            1e-3 * double(haloMicros[std::size_t(r)]) / s, 1e-3 * double(refreshMicros[std::size_t(r)]) / s,
                            1e-3 * double(reduceMicros[std::size_t(r)]) / s,
                            100 * 1e-6 * double(mpiMicros[std::size_t(r)]) / wall, 1e-6 * double(bytes[std::size_t(r)]) / s);
            std::printf("rank 0: %.1f halo refreshes and %.1f reductions per step\n", double(t.refreshes) / s,
                        double(t.reductions) / s);
            double mpiMax = 0, haloMax = 0;
            for (int r = 0; r < comm.size(); ++r) {
                mpiMax = std::max(mpiMax, 1e-6 * double(mpiMicros[std::size_t(r)]) / wall);
                haloMax = std::max(haloMax, 1e-6 * double(bytes[std::size_t(r)]) / s);
            }
            // For scripts/bench_ranks.sh: ranks, threads, particles, ms per step, µs per particle-step, the largest
            // rank's share of the step in MPI (%), the largest rank's halo MB per step.
            std::printf("row:\t%d\t%d\t%.0f\t%.2f\t%.3f\t%.1f\t%.2f\n", comm.size(), threads, n, 1e3 * wall / s,
                        1e6 * wall / s / n, 100 * mpiMax, haloMax);
        }
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "rank %d: error: %s\n", comm.rank(), e.what());
        return 2;
    }
}
