// Scene-level benchmark: runs a scene (default: the 118k dam break) and prints ms per step, the
// per-stage split, solver iterations, particle counts and peak memory per particle.
//   bench_scene [SCENE] [--threads N] [--end-time T] [--set path=value ...]
#include "app/file_util.h"
#include "app/runner.h"
#include "app/scene.h"
#include "coupling/rigid_coupling.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

using namespace swirl;

int main(int argc, char** argv) {
    std::string scenePath = std::string(SWIRL_SOURCE_DIR) + "/assets/scenes/bench/dam_break_118k.json";
    int threads = 0;
    double endTime = -1;
    std::vector<std::string> overrides;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--end-time") && i + 1 < argc) endTime = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--set") && i + 1 < argc) overrides.push_back(argv[++i]);
        else scenePath = argv[i];
    }
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    threads = threads > 0 ? threads : tbb::info::default_concurrency();

    try {
        BuiltScene scene = buildScene(loadScene(scenePath, overrides), scenePath);
        Simulation& sim = *scene.simulation;
        const double end = endTime >= 0 ? endTime : scene.endTime;
        RunStatistics stats;
        const auto t0 = std::chrono::steady_clock::now();
        while (sim.time() < end - 1e-12) {
            sim.step(end);
            stats.add(sim.lastStep());
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
        std::printf("pressure iterations %.2f avg, %d max (%ld steps capped)\n", stats.pressureIterationsSum / steps,
                    stats.pressureIterationsMax, stats.pressureCappedSteps);
        std::printf("divergence iters    %.2f avg, %d max\n", stats.divergenceIterationsSum / steps, stats.divergenceIterationsMax);
        std::printf("density error       %.4f %% avg, %.4f %% max\n", stats.densityErrorSum / steps, stats.densityErrorMax);
        std::printf("divergence error    %.4f %% avg, %.4f %% max\n", stats.divergenceErrorSum / steps, stats.divergenceErrorMax);
        std::printf("simulation memory   %.1f MB (%.0f B per fluid particle)\n", sim.memoryBytes() / 1e6,
                    double(sim.memoryBytes()) / sim.fluid().size());
        std::printf("peak memory (RSS)   %.1f MB (%.0f B per fluid particle)\n", peakMemoryBytes() / 1e6,
                    double(peakMemoryBytes()) / sim.fluid().size());
        std::printf("\n%-26s %10s %10s %7s\n", "stage", "ms/step", "total s", "share");
        const double total = sim.timer().total();
        for (auto& st : sim.timer().stages())
            std::printf("%-26s %10.2f %10.3f %6.1f%%\n", st.name.c_str(), 1000 * st.seconds / steps, st.seconds,
                        total > 0 ? 100 * st.seconds / total : 0.0);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 2;
    }
    return 0;
}
