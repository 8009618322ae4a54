// The 3D dam break stepped on several MPI ranks (issue 19), run by ctest with mpirun on 1, 2 and 4 ranks:
//   - the same fluid particle count as one process alone at every frame (with an emitter and a sink, the same
//     particles come and go);
//   - kinetic and potential energy at t = 0.3 s within 0.1 % of one process alone (the sums are grouped
//     differently, so the solves stop at round-off-different points; the tolerance);
//   - at frames 1 and 2 (t = 1/30, 1/15 s) every particle (by global id) has the position, velocity and ω it has
//     alone within 1e-5 m, 1e-4 m/s and 1e-5 of the largest |ω| (measured: 0 on 2 ranks; 6.7e-8 m, 5.6e-6 m/s and
//     1.8e-7 of the largest |ω| on 4, from float sums grouped differently; a halo that misses the refresh of v
//     or κ before a pass is 5e-4 m and 4e-2 m/s off or more, of micropolar's 1/ρ 5.4e-4 of the largest |ω|).
//     Later, one particle's discrete choices (active set, free surface) can flip on round-off and its path
//     differs by millimetres (frame 5: up to 1 cm for the worst particle), so the late check is on energies;
//   - a second run on the same ranks is bit-identical on every rank (owned particles' x and v);
// Scene (the argument): tests/data/mpi/dam_break_3d.json (5,200 particles, gravity and XSPH) or
// dam_break_3d_micropolar.json (gravity, viscosity and the bounded micropolar model) or
// dam_break_3d_no_slip.json (the same with no-slip wall ghosts) or dam_break_3d_vorticity.json (gravity and
// vorticity confinement): what runs distributed today.
// Prints the figures and the per-rank balance on rank 0; exit code 0 when every check passes on every rank.
#include "app/scene/scene.h"
#include "distributed/communicator.h"
#include "mpi_check.h"
#include "distributed/mpi_distribution.h"
#include "fluid/checksum.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>

using namespace swirl;

namespace {

using test::expect;

struct Result {
    double kinetic = 0, potential = 0, count = 0, seconds = 0;
    long steps = 0;
    std::vector<double> counts;  // fluid particles over all processes at every frame
    std::uint64_t sceneCount = 0;  // the scene's particles, ids 0 … sceneCount − 1
    std::uint64_t checksum = 0;  // this rank's owned particles
    std::size_t owned = 0, halo = 0;
    std::vector<unsigned char> state[2];  // (id, x, v, ω) of every particle at kCompareFrames, all ranks' together
};

constexpr int kCompareFrames[2] = {1, 2};  // t = 1/30 s, 1/15 s

constexpr std::size_t kRecord = 8 + 3 * sizeof(Vec3);  // id, x, v, ω (zero without micropolar)

// (id, x, v, ω) of this process's owned particles, then everyone's (collective when distributed).
std::vector<unsigned char> gatherState(const Communicator* comm, Simulation& sim) {
    const auto& id = sim.fluid().get<std::uint64_t>(MpiDistribution::kIdField);
    const auto& x = sim.fluid().get<Vec3>("x");
    const auto& v = sim.fluid().get<Vec3>("v");
    const Vec3* w = sim.fluid().has("micropolar.omega") ? sim.fluid().get<Vec3>("micropolar.omega").data() : nullptr;
    std::vector<unsigned char> mine(sim.ownedCount() * kRecord);
    for (std::size_t i = 0; i < sim.ownedCount(); ++i) {
        const Vec3 wi = w ? w[i] : Vec3::Zero();
        unsigned char* r = mine.data() + i * kRecord;
        std::memcpy(r, &id[i], 8);
        std::memcpy(r + 8, static_cast<const void*>(&x[i]), sizeof(Vec3));
        std::memcpy(r + 8 + sizeof(Vec3), static_cast<const void*>(&v[i]), sizeof(Vec3));
        std::memcpy(r + 8 + 2 * sizeof(Vec3), static_cast<const void*>(&wi), sizeof(Vec3));
    }
    return comm ? comm->allGatherBytes(mine) : mine;
}

struct ParticleState {
    Vec3 x, v, w;
};
ParticleState readRecord(const unsigned char* r, std::uint64_t& id) {
    ParticleState p;
    std::memcpy(&id, r, 8);
    std::memcpy(static_cast<void*>(&p.x), r + 8, sizeof(Vec3));
    std::memcpy(static_cast<void*>(&p.v), r + 8 + sizeof(Vec3), sizeof(Vec3));
    std::memcpy(static_cast<void*>(&p.w), r + 8 + 2 * sizeof(Vec3), sizeof(Vec3));
    return p;
}

struct Difference {
    double x = INFINITY, v = INFINITY, w = INFINITY;
    double largestOmega = 0;  // max |ω| of the reference state, 1/s
};

constexpr std::uint64_t kEmitted = ~std::uint64_t(0);  // alone, an emitted particle's id (the field's default)

// Largest |Δx|, |Δv| and |Δω| between two gathered states, particle by particle (by id), over the scene's particles
// (ids below `sceneCount`: an emitter's particles are numbered by the distribution in the order they came in, and
// alone not at all); infinite if those ids differ.
Difference stateDifference(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b, std::uint64_t sceneCount) {
    std::map<std::uint64_t, ParticleState> byId;
    std::size_t scene = 0;
    for (std::size_t k = 0; k + kRecord <= b.size(); k += kRecord) {
        std::uint64_t id;
        const ParticleState p = readRecord(b.data() + k, id);
        if (id >= sceneCount) continue;
        byId[id] = p;
        ++scene;
    }
    if (a.size() != b.size() || byId.size() != scene) return {};
    Difference d{0, 0, 0};
    double wmax = 0;
    for (std::size_t k = 0; k + kRecord <= a.size(); k += kRecord) {
        std::uint64_t id;
        const ParticleState p = readRecord(a.data() + k, id);
        if (id >= sceneCount) continue;
        const auto it = byId.find(id);
        if (it == byId.end()) return {};
        d.x = std::max(d.x, double((p.x - it->second.x).norm()));
        d.v = std::max(d.v, double((p.v - it->second.v).norm()));
        d.w = std::max(d.w, double((p.w - it->second.w).norm()));
        wmax = std::max(wmax, double(it->second.w.norm()));
        --scene;
    }
    if (scene != 0) return {};
    d.largestOmega = wmax;
    return d;
}

std::string kScene = std::string(SWIRL_SOURCE_DIR) + "/tests/data/mpi/dam_break_3d.json";

Result run(const Communicator* comm) {
    const Json resolved = loadScene(kScene, {});
    std::unique_ptr<MpiDistribution> distribution;
    if (comm) distribution = std::make_unique<MpiDistribution>(*comm);
    BuiltScene scene = buildScene(resolved, kScene, distribution.get());
    Simulation& sim = *scene.simulation;
    if (!comm) {  // alone: the same ids, in scene order, before the first sort
        auto& id = sim.fluid().add<std::uint64_t>(MpiDistribution::kIdField, kEmitted);
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) id[i] = i;
    }
    Result r;
    r.sceneCount = std::uint64_t(sim.totalFluidCount());
    const auto t0 = std::chrono::steady_clock::now();
    // Frame by frame (the steps land on the frame times), so that states are compared at the same time.
    const int frames = int(std::lround(scene.endTime * scene.fps));
    for (int f = 1; f <= frames; ++f) {
        const double frameTime = f / scene.fps;
        while (sim.time() < frameTime - 1e-12) {
            sim.step(frameTime);
            ++r.steps;
        }
        r.counts.push_back(sim.totalFluidCount());
        for (int k = 0; k < 2; ++k)
            if (f == kCompareFrames[k]) r.state[k] = gatherState(comm, sim);
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Diagnostics d = sim.diagnostics();
    r.kinetic = d.kineticEnergy;
    r.potential = d.potentialEnergy;
    r.count = sim.totalFluidCount();
    r.owned = sim.ownedCount();
    r.halo = sim.fluid().size() - sim.ownedCount();
    const std::size_t bytes = r.owned * sizeof(Vec3);
    r.checksum = fnv1a(sim.fluid().get<Vec3>("v").data(), bytes, fnv1a(sim.fluid().get<Vec3>("x").data(), bytes));
    return r;
}

}  // namespace

int main(int argc, char** argv) {
    const Communicator& comm = Communicator::world();
    if (argc > 1) kScene = argv[1];
    const auto threads = test::coresPerRank(comm);
    const Result a = run(&comm), b = run(&comm);
    // One process alone, on rank 0 (the others wait at the next collective).
    Result alone;
    if (comm.rank() == 0) alone = run(nullptr);

    const std::vector<std::uint64_t> owned = comm.allGather(a.owned), halo = comm.allGather(a.halo);
    if (comm.rank() == 0) {
        std::printf("%s\n", kScene.c_str());
        std::printf("%d ranks: %.0f particles, %ld steps, %.2f s; kinetic %.9g J (alone %.9g, %+.2e), potential %.9g J "
                    "(alone %.9g, %+.2e); alone %ld steps, %.2f s\n",
                    comm.size(), a.count, a.steps, a.seconds, a.kinetic, alone.kinetic,
                    (a.kinetic - alone.kinetic) / alone.kinetic, a.potential, alone.potential,
                    (a.potential - alone.potential) / std::abs(alone.potential), alone.steps, alone.seconds);
        for (int r = 0; r < comm.size(); ++r)
            std::printf("  rank %d: %llu owned, %llu halo\n", r, (unsigned long long)owned[std::size_t(r)],
                        (unsigned long long)halo[std::size_t(r)]);
    }
    const bool rank0 = comm.rank() == 0;
    expect(comm, !rank0 || (a.counts == alone.counts && a.count == alone.count),
           "the fluid particle count equals one process's at every frame");
    expect(comm, !rank0 || std::abs(a.kinetic - alone.kinetic) <= 1e-3 * std::abs(alone.kinetic),
           "kinetic energy at 0.3 s within 0.1 % of one process alone");
    expect(comm, !rank0 || std::abs(a.potential - alone.potential) <= 1e-3 * std::abs(alone.potential),
           "potential energy at 0.3 s within 0.1 % of one process alone");
    for (int k = 0; k < 2; ++k) {
        const Difference d = rank0 ? stateDifference(a.state[k], alone.state[k], alone.sceneCount) : Difference{0, 0, 0};
        if (rank0)
            std::printf("frame %d: largest |dx| %.2e m, |dv| %.2e m/s, |dw| %.2e 1/s (largest |w| %.2e 1/s) against one process\n",
                        kCompareFrames[k], d.x, d.v, d.w, d.largestOmega);
        expect(comm, d.x <= 1e-5 && d.v <= 1e-4 && d.w <= 1e-5 * d.largestOmega + 1e-12,
               "every particle's x, v and ω at frame " + std::to_string(kCompareFrames[k]) + " equal one process's within round-off");
    }
    expect(comm, a.checksum == b.checksum && a.steps == b.steps && a.owned == b.owned,
           "a second run on the same ranks is bit-identical");
    return test::mpiFailures() == 0 ? 0 : 1;
}
