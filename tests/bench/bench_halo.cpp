// Halo census for the MPI design (docs/scale-out.md, issue 19): runs a scene on one process to a time, then, for
// each rank count, cuts the Morton curve of cells of edge h by weight (three weightings, below; Domain::rebalance
// takes the pair counts) and counts what each rank would own and receive as halo (distributed/
// morton_partition.h haloCensus: the same counts Domain::buildHalo gives under mpirun, tests/mpi). Bytes per
// step follow the design note's table: x, v, id (32 B) after migration, ρ (4 B), then p and M p (4 + 12 B) per CG
// iteration of each solve (the divergence solve's first pass counts as one), with ω, 1/ρ (16 B) when micropolar
// is named and v* (12 B) with XSPH.
//   bench_halo [SCENE] [--end-time T] [--ranks "2 4 8 16 64"] [--set path=value ...]
#include "app/run/run_statistics.h"
#include "app/scene/scene.h"
#include "distributed/morton_partition.h"
#include "fluid/effects/micropolar.h"
#include "fluid/effects/xsph.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <numeric>
#include <sstream>
#include <string>

using namespace swirl;

int main(int argc, char** argv) {
    std::string scenePath = std::string(SWIRL_SOURCE_DIR) + "/assets/scenes/bench/dam_break_118k.json";
    double endTime = 0.3;
    std::string rankList = "2 4 8 16 64";
    std::vector<std::string> overrides;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--end-time") && i + 1 < argc) endTime = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--ranks") && i + 1 < argc) rankList = argv[++i];
        else if (!std::strcmp(argv[i], "--set") && i + 1 < argc) overrides.push_back(argv[++i]);
        else scenePath = argv[i];
    }
    try {
        BuiltScene scene = buildScene(loadScene(scenePath, overrides), scenePath);
        Simulation& sim = *scene.simulation;
        RunStatistics stats;
        // At least one step: the pair weights need its neighbour lists.
        do {
            sim.step(std::max(endTime, 1e-300));
            stats.add(sim.lastStep());
        } while (sim.time() < endTime - 1e-12);
        const double steps = double(std::max(1L, stats.steps));
        const double densityIterations = double(stats.pressureIterationsSum) / steps;
        const double divergenceIterations = double(stats.divergenceIterationsSum) / steps;
        double bytesPerHaloParticle = 32 + 4 + 16 * (1 + divergenceIterations) + 16 * densityIterations;
        if (sim.findEffect<Micropolar>()) bytesPerHaloParticle += 16;
        if (sim.findEffect<Xsph>()) bytesPerHaloParticle += 12;

        const double h = sim.settings().supportRadius();
        const GridSpec cells = GridSpec::covering(sim.settings().domain.expanded(h), h, sim.dimension());
        const Vec3* x = sim.fluid().get<Vec3>("x").data();
        const Vec3* xb = sim.boundary().get<Vec3>("x").data();
        // Three weights for the cuts: fluid particles; fluid + boundary particles (the first plan of
        // docs/scale-out.md); each fluid particle's pairs (fluid + boundary neighbours), the closest to the work
        // of a step (what Domain::rebalance is given).
        const auto histogramOf = [&](int weighting) {
            std::map<std::uint64_t, double> weight;
            for (std::size_t i = 0; i < sim.fluid().size(); ++i)
                weight[mortonKeyOf(cells, x[i])] +=
                    weighting == 2 ? double(sim.fluidNeighbors().count(i) + sim.boundaryNeighbors().count(i)) : 1.0;
            if (weighting == 1)
                for (std::size_t i = 0; i < sim.boundary().size(); ++i) weight[mortonKeyOf(cells, xb[i])] += 1;
            std::vector<CellWeight> histogram;
            for (const auto& [key, w] : weight) histogram.push_back({key, w});
            return histogram;
        };
        const std::vector<CellWeight> pairs = histogramOf(2);

        std::printf("scene %s at t = %.3f s: %zu fluid, %zu boundary particles; %.2f density and %.2f divergence "
                    "iterations per step over %ld steps; %.0f B per halo particle and step\n",
                    scenePath.c_str(), sim.time(), sim.fluid().size(), sim.boundary().size(), densityIterations,
                    divergenceIterations, stats.steps, bytesPerHaloParticle);
        const char* names[] = {"fluid particles", "fluid + boundary particles", "pairs of the fluid particles"};
        for (int weighting = 0; weighting < 3; ++weighting) {
            const std::vector<CellWeight> histogram = histogramOf(weighting);
            std::printf("\nweight: %s\n| ranks | fluid per rank (mean) | halo per rank, mean / max | halo / owned, mean / max | "
                        "fluid imbalance | pair (work) imbalance | halo bytes per step, mean / max rank |\n"
                        "|---|---|---|---|---|---|---|\n", names[weighting]);
            std::istringstream in(rankList);
            for (int ranks; in >> ranks;) {
                const MortonPartition p = MortonPartition::balanced(histogram, ranks);
                const HaloCensus c = haloCensus(p, cells, x, sim.fluid().size());
                double haloSum = 0, haloMax = 0, shareMax = 0, ownedMax = 0;
                for (int r = 0; r < ranks; ++r) {
                    const double owned = double(c.owned[std::size_t(r)]), halo = double(c.halo[std::size_t(r)]);
                    haloSum += halo;
                    haloMax = std::max(haloMax, halo);
                    ownedMax = std::max(ownedMax, owned);
                    if (owned > 0) shareMax = std::max(shareMax, halo / owned);
                }
                const double ownedMean = double(sim.fluid().size()) / ranks, haloMean = haloSum / ranks;
                std::printf("| %d | %.0f | %.0f / %.0f | %.1f %% / %.1f %% | %.3f | %.3f | %.2f / %.2f MB |\n", ranks, ownedMean,
                            haloMean, haloMax, 100 * haloMean / ownedMean, 100 * shareMax, ownedMax / ownedMean,
                            p.imbalance(pairs), haloMean * bytesPerHaloParticle / 1e6, haloMax * bytesPerHaloParticle / 1e6);
            }
        }
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 2;
    }
}
