// Scene-level benchmark: runs a scene (default: the 118k dam break) and prints ms per step, the
// per-stage split, solver iterations, particle counts, the fluid fields allocated and peak memory per particle.
//   bench_scene [SCENE] [--threads N] [--end-time T] [--steps K] [--skip-steps S] [--set path=value ...]
// --steps K stops after K steps (whatever the end time); --skip-steps S runs S steps first and times only
// the rest (the first steps of a resting block settle the lattice and need more iterations). The last line,
// `row: ...`, is one tab-separated record for scripts (scripts/bench_scaling.sh).
#include "app/output/file_util.h"
#include "app/run/runner.h"
#include "app/scene/scene.h"
#include "coupling/rigid_coupling.h"
#include "fluid/checksum.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <chrono>
#include <sys/resource.h>
#include <cstdint>
#include <fstream>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

using namespace swirl;

namespace {
// The first three fields of /proc/loadavg (1, 5, 15 min): the machine is shared, every figure goes with it.
// User + system CPU seconds of this process so far: with the machine shared, wall time includes the time
// the scheduler gave other jobs; CPU time does not (it still includes their effect on caches and memory).
double cpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
std::string loadAverage() {
    std::ifstream in("/proc/loadavg");
    std::string a, b, c;
    in >> a >> b >> c;
    return a + " " + b + " " + c;
}
}  // namespace

int main(int argc, char** argv) {
    std::string scenePath = std::string(SWIRL_SOURCE_DIR) + "/assets/scenes/bench/dam_break_118k.json";
    int threads = 0;
    double endTime = -1;
    long maxSteps = -1, skipSteps = 0;
    std::vector<std::string> overrides;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--end-time") && i + 1 < argc) endTime = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--set") && i + 1 < argc) overrides.push_back(argv[++i]);
        else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc) maxSteps = std::atol(argv[++i]);
        else if (!std::strcmp(argv[i], "--skip-steps") && i + 1 < argc) skipSteps = std::atol(argv[++i]);
        else scenePath = argv[i];
    }
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    threads = threads > 0 ? threads : tbb::info::default_concurrency();

    try {
        BuiltScene scene = buildScene(loadScene(scenePath, overrides), scenePath);
        Simulation& sim = *scene.simulation;
        const double end = endTime >= 0 ? endTime : scene.endTime;
        const std::string loadBefore = loadAverage();
        for (long k = 0; k < skipSteps && sim.time() < end - 1e-12; ++k) sim.step(end);
        sim.timer().reset();
        RunStatistics stats;
        const double cpu0 = cpuSeconds();
        const auto t0 = std::chrono::steady_clock::now();
        while (sim.time() < end - 1e-12 && (maxSteps < 0 || stats.steps < maxSteps)) {
            sim.step(end);
            stats.add(sim.lastStep());
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double cpu = cpuSeconds() - cpu0;
        const double steps = double(std::max(1L, stats.steps));
        std::printf("scene               %s\n", scenePath.c_str());
        std::printf("threads             %d\n", threads);
        std::printf("fluid particles     %zu\n", sim.fluid().size());
        std::printf("boundary particles  %zu\n", sim.boundary().size());
        if (scene.rigid)
            for (const BodyState& b : scene.rigid->states())
                std::printf("  body %-14s %zu samples (%s)\n", b.name.c_str(), b.boundaryParticles,
                            b.motion == BodyMotion::Static ? "static" : "moving");
        std::printf("steps               %ld (%.3f s simulated, dt %.2e .. %.2e s)\n", stats.steps, sim.time(), stats.minDt, stats.maxDt);
        std::printf("ms per step         %.2f\n", 1000 * wall / steps);
        std::printf("us per particle-step %.3f\n", 1e6 * wall / steps / double(sim.fluid().size()));
        std::printf("cpu us per particle-step %.3f (CPU time of all threads; %.2f cores busy on average)\n",
                    1e6 * cpu / steps / double(sim.fluid().size()), wall > 0 ? cpu / wall : 0.0);
        std::printf("pressure iterations %.2f avg, %d max (%ld steps capped)\n", stats.pressureIterationsSum / steps,
                    stats.pressureIterationsMax, stats.pressureCappedSteps);
        std::printf("divergence iters    %.2f avg, %d max\n", stats.divergenceIterationsSum / steps, stats.divergenceIterationsMax);
        std::printf("density error       %.4f %% avg, %.4f %% max\n", stats.densityErrorSum / steps, stats.densityErrorMax);
        std::printf("divergence error    %.4f %% avg, %.4f %% max\n", stats.divergenceErrorSum / steps, stats.divergenceErrorMax);
        std::printf("simulation memory   %.1f MB (%.0f B per fluid particle)\n", sim.memoryBytes() / 1e6,
                    double(sim.memoryBytes()) / sim.fluid().size());
        std::printf("peak memory (RSS)   %.1f MB (%.0f B per fluid particle)\n", peakMemoryBytes() / 1e6,
                    double(peakMemoryBytes()) / sim.fluid().size());
        // FNV-1a over the bytes of x and v: equal checksums = bit-identical runs (A/B of an optimisation).
        const std::uint64_t hash = stateChecksum(sim);
        std::printf("state checksum      %016llx (x, v after the last step)\n", (unsigned long long)hash);
        std::printf("load average        %s (before) / %s (after)\n", loadBefore.c_str(), loadAverage().c_str());
        std::printf("fluid fields        %zu B per particle:", sim.fluid().memoryBytes() / std::max<std::size_t>(1, sim.fluid().size()));
        for (const std::string& f : sim.fluid().fieldNames()) std::printf(" %s", f.c_str());
        std::printf("\nneighbor pairs      %.1f fluid, %.1f boundary per fluid particle\n",
                    double(sim.fluidNeighbors().totalPairs()) / double(sim.fluid().size()),
                    double(sim.boundaryNeighbors().totalPairs()) / double(sim.fluid().size()));
        std::printf("\n%-26s %10s %10s %7s\n", "stage", "ms/step", "total s", "share");
        const double total = sim.timer().total();
        for (auto& st : sim.timer().stages())
            std::printf("%-26s %10.2f %10.3f %6.1f%%\n", st.name.c_str(), 1000 * st.seconds / steps, st.seconds,
                        total > 0 ? 100 * st.seconds / total : 0.0);
        // fluid, boundary, threads, steps, ms/step, µs per particle-step, density iterations, density solve ms,
        // ns per particle and density iteration (solve time over iterations + 1: the warm start and the first error pass are one neighbor pass each, an iteration two),
        // simulation bytes per particle, peak RSS bytes per particle, load average, CPU µs per particle-step
        double densityMs = 0;
        for (auto& st : sim.timer().stages())
            if (st.name == "density solve") densityMs = 1000 * st.seconds / steps;
        const double iters = stats.pressureIterationsSum / steps;
        std::printf("\nrow:\t%zu\t%zu\t%d\t%ld\t%.2f\t%.3f\t%.2f\t%.2f\t%.1f\t%.0f\t%.0f\t%s\t%.3f\n", sim.fluid().size(),
                    sim.boundary().size(), threads, stats.steps, 1000 * wall / steps, 1e6 * wall / steps / double(sim.fluid().size()),
                    iters, densityMs, 1e6 * densityMs / (iters + 1.0) / double(sim.fluid().size()),
                    double(sim.memoryBytes()) / sim.fluid().size(), double(peakMemoryBytes()) / sim.fluid().size(),
                    loadAverage().c_str(), 1e6 * cpu / steps / double(sim.fluid().size()));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 2;
    }
    return 0;
}
