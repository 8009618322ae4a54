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
    bool countsBalance = true;     // at every frame: the scene's particles + emitted − removed
    std::size_t mostChangedInAStep = 0;  // particles the emitter added and the sink removed in one step, at most
    double mass = 0;
    Vec3d gravity = Vec3d::Zero();
    std::vector<unsigned char> last;  // (id, x, v, ω) of every particle at the last frame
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

// Kinetic and potential energy (J) of the particles two gathered states both hold: the scene's particles by id,
// and the emitted ones (numbered differently in the two runs) when both runs hold as many of them.
struct CommonEnergies {
    double kineticA = 0, kineticB = 0, potentialA = 0, potentialB = 0;
    std::size_t particles = 0;
};
CommonEnergies commonEnergies(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b,
                              std::uint64_t sceneCount, double mass, const Vec3d& g) {
    auto read = [&](const std::vector<unsigned char>& s, std::map<std::uint64_t, ParticleState>& scene,
                    std::vector<ParticleState>& emitted) {
        for (std::size_t k = 0; k + kRecord <= s.size(); k += kRecord) {
            std::uint64_t id;
            const ParticleState p = readRecord(s.data() + k, id);
            if (id < sceneCount)
                scene[id] = p;
            else
                emitted.push_back(p);
        }
    };
    std::map<std::uint64_t, ParticleState> sa, sb;
    std::vector<ParticleState> ea, eb;
    read(a, sa, ea);
    read(b, sb, eb);
    CommonEnergies e;
    auto add = [&](const ParticleState& p, double& kinetic, double& potential) {
        kinetic += 0.5 * mass * double(p.v.squaredNorm());
        potential -= mass * g.dot(p.x.cast<double>());
    };
    for (const auto& [id, p] : sa) {
        const auto it = sb.find(id);
        if (it == sb.end()) continue;
        add(p, e.kineticA, e.potentialA);
        add(it->second, e.kineticB, e.potentialB);
        ++e.particles;
    }
    if (ea.size() == eb.size()) {
        for (const ParticleState& p : ea) add(p, e.kineticA, e.potentialA);
        for (const ParticleState& p : eb) add(p, e.kineticB, e.potentialB);
        e.particles += ea.size();
    }
    return e;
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
            const std::size_t changed = sim.emittedParticles() + sim.removedParticles();
            sim.step(frameTime);
            ++r.steps;
            r.mostChangedInAStep = std::max(r.mostChangedInAStep, sim.emittedParticles() + sim.removedParticles() - changed);
        }
        r.counts.push_back(sim.totalFluidCount());
        r.countsBalance = r.countsBalance && r.counts.back() == double(r.sceneCount + sim.emittedParticles() - sim.removedParticles());
        for (int k = 0; k < 2; ++k)
            if (f == kCompareFrames[k]) r.state[k] = gatherState(comm, sim);
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.last = gatherState(comm, sim);
    r.mass = sim.particleMass();
    r.gravity = sim.gravity();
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
    std::size_t countShift = 0;  // largest |count − one process's| over the frames
    if (rank0)
        for (std::size_t f = 0; f < std::min(a.counts.size(), alone.counts.size()); ++f)
            countShift = std::max(countShift, std::size_t(std::abs(a.counts[f] - alone.counts[f])));
    expect(comm, a.countsBalance && b.countsBalance,
           "the fluid particle count is the scene's plus the emitted less the sunk at every frame (none lost or "
           "duplicated between ranks)");
    // Round-off moves a particle's crossing of the sink's face (or an emitted layer's release) by a step either
    // way: the counts may then differ by what one step adds or removes, at most. Without emitters and sinks
    // they are equal.
    if (rank0)
        std::printf("fluid particle count: largest difference %zu from one process over the frames; one step added "
                    "or removed %zu at most\n", countShift, alone.mostChangedInAStep);
    expect(comm, !rank0 || (a.counts.size() == alone.counts.size() && countShift <= alone.mostChangedInAStep),
           "the fluid particle count equals one process's at every frame, to what one step adds or removes");
    // Energies of the particles both runs hold: a particle sunk a step earlier in one run would otherwise count
    // with its whole energy. 0.1 % where nothing enters or leaves (measured ≤ 2.9e-4 on 2 and 4 ranks, Release
    // builds with AVX-512 and with AVX2); 1 % with an emitter and a sink, where a particle removed a step earlier
    // also changes its neighbours' pressure in that step (measured ≤ 2.7e-4 with AVX-512, ≤ 5.9e-3 with AVX2).
    const double energyTolerance = alone.mostChangedInAStep > 0 ? 1e-2 : 1e-3;
    const CommonEnergies e = rank0 ? commonEnergies(a.last, alone.last, alone.sceneCount, alone.mass, alone.gravity)
                                   : CommonEnergies{};
    if (rank0)
        std::printf("the %zu particles both runs hold: kinetic %.9g J (alone %.9g, %+.2e), potential %.9g J (alone "
                    "%.9g, %+.2e)\n",
                    e.particles, e.kineticA, e.kineticB, (e.kineticA - e.kineticB) / e.kineticB, e.potentialA,
                    e.potentialB, (e.potentialA - e.potentialB) / std::abs(e.potentialB));
    const std::string within = " within " + std::to_string(int(std::lround(1000 * energyTolerance)) / 10.0).substr(0, 3) + " %";
    expect(comm, !rank0 || std::abs(e.kineticA - e.kineticB) <= energyTolerance * std::abs(e.kineticB),
           "kinetic energy at 0.3 s" + within + " of one process alone");
    expect(comm, !rank0 || std::abs(e.potentialA - e.potentialB) <= energyTolerance * std::abs(e.potentialB),
           "potential energy at 0.3 s" + within + " of one process alone");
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
