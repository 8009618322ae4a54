#include "app/run/distributed_run.h"

#include "app/exit_codes.h"
#include "app/output/body_writer.h"
#include "app/output/energy_writer.h"
#include "app/output/frame_outputs.h"
#include "app/output/file_util.h"
#include "app/output/ply_writer.h"
#include "app/run/run_limits.h"
#include "app/run/run_loop.h"
#include "app/run/run_statistics.h"
#include "app/scene/scene.h"
#include "distributed/communicator.h"
#include "distributed/mpi_distribution.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>

namespace swirl {

namespace {

// The outputs a distributed run writes so far: particles, bodies, energy, VDB, previews and the summary. The first
// other one named, or "".
std::string unsupportedOutput(const BuiltScene& scene, const RunOptions& opt) {
    for (const auto& [key, value] : scene.outputs.items()) {
        if (key == "particles" || key == "bodies" || key == "energy" || key == "vdb" || key == "preview") continue;
        if (key == "checkpoint_every" && value.is_number() && value.get<double>() == 0) continue;
        return "outputs." + key;
    }
    if (opt.checkpointEvery > 0) return "--checkpoint-every";
    return "";
}

// One frame's particles on rank 0, in the scene's order (by global id): x, v, ρ, κ and ω when present.
class FrameGather {
public:
    explicit FrameGather(const Simulation& sim) : omega_(sim.fluid().has("micropolar.omega")) {
        frame_.add<Vec3>("x");
        frame_.add<Vec3>("v");
        frame_.add<Real>("density", Real(0));
        frame_.add<Real>("dfsph.kappa", Real(0));
        if (omega_) frame_.add<Vec3>("micropolar.omega");
    }

    // Collective. Returns the particle count gathered (on rank 0; 0 elsewhere).
    std::size_t gather(const Communicator& comm, const Simulation& sim) {
        const ParticleStore& f = sim.fluid();
        const std::size_t n = sim.ownedCount(), record = recordBytes();
        std::vector<unsigned char> mine(n * record);
        const auto* id = f.get<std::uint64_t>(MpiDistribution::kIdField).data();
        const Vec3 *x = f.get<Vec3>("x").data(), *v = f.get<Vec3>("v").data();
        const Real *rho = f.get<Real>("density").data(), *kappa = f.get<Real>("dfsph.kappa").data();
        const Vec3* w = omega_ ? f.get<Vec3>("micropolar.omega").data() : nullptr;
        for (std::size_t i = 0; i < n; ++i) {
            unsigned char* r = mine.data() + i * record;
            std::memcpy(r, &id[i], 8);
            std::memcpy(r + 8, static_cast<const void*>(&x[i]), sizeof(Vec3));
            std::memcpy(r + 8 + sizeof(Vec3), static_cast<const void*>(&v[i]), sizeof(Vec3));
            std::memcpy(r + 8 + 2 * sizeof(Vec3), &rho[i], sizeof(Real));
            std::memcpy(r + 8 + 2 * sizeof(Vec3) + sizeof(Real), &kappa[i], sizeof(Real));
            if (w) std::memcpy(r + 8 + 2 * sizeof(Vec3) + 2 * sizeof(Real), static_cast<const void*>(&w[i]), sizeof(Vec3));
        }
        const std::vector<unsigned char> all = comm.gatherBytes(mine);
        if (comm.rank() != 0) return 0;
        const std::size_t total = all.size() / record;
        frame_.resize(total);
        for (std::size_t k = 0; k < total; ++k) {
            const unsigned char* r = all.data() + k * record;
            std::uint64_t i;
            std::memcpy(&i, r, 8);
            if (i >= total) throw std::logic_error("distributed run: particle ids are not 0 … N-1");
            std::memcpy(static_cast<void*>(&frame_.get<Vec3>("x")[i]), r + 8, sizeof(Vec3));
            std::memcpy(static_cast<void*>(&frame_.get<Vec3>("v")[i]), r + 8 + sizeof(Vec3), sizeof(Vec3));
            std::memcpy(&frame_.get<Real>("density")[i], r + 8 + 2 * sizeof(Vec3), sizeof(Real));
            std::memcpy(&frame_.get<Real>("dfsph.kappa")[i], r + 8 + 2 * sizeof(Vec3) + sizeof(Real), sizeof(Real));
            if (omega_)
                std::memcpy(static_cast<void*>(&frame_.get<Vec3>("micropolar.omega")[i]),
                            r + 8 + 2 * sizeof(Vec3) + 2 * sizeof(Real), sizeof(Vec3));
        }
        return total;
    }
    const ParticleStore& frame() const { return frame_; }
    // The gathered frame as the VDB and preview exporters read it.
    ParticleView view(const Simulation& sim) const {
        ParticleView v;
        v.size = frame_.size();
        v.position = frame_.get<Vec3>("x").data();
        v.velocity = frame_.get<Vec3>("v").data();
        v.density = frame_.get<Real>("density").data();
        if (omega_) v.omega = frame_.get<Vec3>("micropolar.omega").data();
        v.radius = sim.settings().particleRadius;
        v.mass = sim.particleMass();
        v.restDensity = sim.restDensity();
        return v;
    }

private:
    std::size_t recordBytes() const { return 8 + 2 * sizeof(Vec3) + 2 * sizeof(Real) + (omega_ ? sizeof(Vec3) : 0); }
    bool omega_;
    ParticleStore frame_;
};

struct Prepared {
    std::unique_ptr<MpiDistribution> distribution;
    BuiltScene scene;
    std::unique_ptr<FrameOutputs> exporters;  // VDB and previews, written by rank 0 from the gathered particles
    std::string outDir;
};

// The scene built on every rank, its outputs checked; an error is every rank's (rank 0 says it).
int prepare(const Communicator& comm, const RunOptions& opt, Prepared& p) {
    const bool root = comm.rank() == 0;
    std::string error;
    int code = kExitSuccess;
    try {
        p.distribution = std::make_unique<MpiDistribution>(comm);
        p.scene = buildScene(loadScene(opt.scenePath, opt.overrides), opt.scenePath, p.distribution.get());
        p.outDir = opt.outDir.empty() ? "out/" + std::filesystem::path(opt.scenePath).stem().string() : opt.outDir;
        p.exporters = std::make_unique<FrameOutputs>(p.scene.outputs, *p.scene.simulation, p.scene.name, opt.scenePath);
        if (const std::string what = unsupportedOutput(p.scene, opt); !what.empty()) {
            error = what + " is not written by a run on several MPI ranks yet (particles and --summary are; "
                           "docs/scale-out.md): run it on one rank, or leave it out";
            code = kExitSeveralRanks;
        } else if (root && (p.scene.writeParticles || p.scene.writeBodies || p.scene.writeEnergy || p.exporters->any() ||
                            !opt.summaryPath.empty())) {
            ensureWritableDirectory(p.outDir);
            if (!opt.summaryPath.empty()) {
                const auto parent = std::filesystem::path(opt.summaryPath).parent_path();
                if (!parent.empty()) ensureWritableDirectory(parent.string());
            }
        }
    } catch (const std::exception& e) {
        // A scene error, or what the distributed step does not run yet (the same on every rank).
        error = e.what();
        code = error.find("cannot run on several processes") != std::string::npos ? kExitSeveralRanks : kExitBadInput;
    }
    int failing = -1;
    std::string message;
    if (!comm.anyRankFailed(code != kExitSuccess, error + "\n" + std::to_string(code), &failing, &message)) return kExitSuccess;
    const std::size_t cut = message.rfind('\n');
    if (root) std::cerr << "error: " << message.substr(0, cut) << "\n";
    return std::atoi(message.c_str() + cut + 1);
}

Json balanceSummary(const Communicator& comm, const Simulation& sim, const MpiDistribution& d, double wall, double steps) {
    const auto owned = comm.allGather(sim.ownedCount());
    const auto halo = comm.allGather(sim.fluid().size() - sim.ownedCount());
    const auto mpiMicros = comm.allGather(std::uint64_t(d.traffic().seconds() * 1e6));
    const auto haloBytes = comm.allGather(d.traffic().haloBytes);
    Json ranks = Json::array();
    double mean = 0, largest = 0;
    for (int r = 0; r < comm.size(); ++r) {
        const std::size_t k = std::size_t(r);
        ranks.push_back({{"rank", r}, {"owned_particles", owned[k]}, {"halo_particles", halo[k]},
                         {"mpi_share_of_wall", 1e-6 * double(mpiMicros[k]) / std::max(wall, 1e-12)},
                         {"halo_bytes_per_step", double(haloBytes[k]) / steps}});
        mean += double(owned[k]) / comm.size();
        largest = std::max(largest, double(owned[k]));
    }
    return {{"per_rank", ranks}, {"owned_imbalance", mean > 0 ? largest / mean : 1.0}};
}

// The summary's keys are those of a run on one process where they apply (runner.h), plus ranks and balance.
Json summary(const Prepared& p, const RunStatistics& stats, const Diagnostics& d, const Json& balance, int ranks,
             int threads, int frames, double wall) {
    const Simulation& sim = *p.scene.simulation;
    const double steps = double(std::max(1L, stats.steps));
    Json s;
    s["scene"] = p.scene.name;
    s["ranks"] = ranks;
    s["threads"] = threads;
    s["fluid_particles"] = std::uint64_t(sim.totalFluidCount());
    s["boundary_particles"] = sim.boundary().size();
    s["steps"] = stats.steps;
    s["frames_written"] = p.scene.writeParticles ? frames : 0;
    s["simulated_seconds"] = sim.time();
    s["wall_seconds"] = wall;
    s["ms_per_step"] = 1e3 * wall / steps;
    s["us_per_particle_step"] = 1e6 * wall / steps / std::max(1.0, sim.totalFluidCount());
    s["pressure_iterations"] = {{"avg", double(stats.pressureIterationsSum) / steps}, {"max", stats.pressureIterationsMax}};
    s["kinetic_energy"] = d.kineticEnergy;
    s["potential_energy"] = d.potentialEnergy;
    s["linear_momentum"] = {d.linearMomentum[0], d.linearMomentum[1], d.linearMomentum[2]};
    s["max_speed"] = d.maxSpeed;
    s["nan_detected"] = false;
    s["particles_outside_domain"] = d.outsideDomain;
    s["balance"] = balance;
    return s;
}

}  // namespace

int runDistributedScene(const RunOptions& opt) {
    const Communicator& comm = Communicator::world();
    const bool root = comm.rank() == 0;
    const int threads = opt.threads > 0 ? opt.threads : std::max(1, tbb::info::default_concurrency() / comm.size());
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    Prepared p;
    if (const int code = prepare(comm, opt, p); code != kExitSuccess) return code;
    Simulation& sim = *p.scene.simulation;
    const double end = opt.endTime >= 0 ? opt.endTime : p.scene.endTime;
    if (root && !opt.quiet)
        std::fprintf(stderr, "swirl: %s: %.0f fluid particles, %zu boundary particles, %dD, r = %g m, %d MPI ranks x %d threads\n",
                     p.scene.name.c_str(), sim.totalFluidCount(), sim.boundary().size(), sim.dimension(),
                     sim.settings().particleRadius, comm.size(), threads);
    FrameGather gather(sim);
    // The bodies move identically on every rank (the fluid's forces on them are summed in rank order before
    // Bullet steps), so rank 0 writes them; the others restart their frame averages as its writer does.
    std::unique_ptr<BodyWriter> bodies;
    if (root && p.scene.writeBodies && p.scene.rigid) bodies = std::make_unique<BodyWriter>(p.outDir, p.scene.writeBodyMeshes);
    // energy.csv: every rank takes part in its sums, rank 0 writes it.
    std::unique_ptr<EnergyWriter> energy;
    if (p.scene.writeEnergy) energy = std::make_unique<EnergyWriter>(p.outDir, p.scene.energy, sim);
    const bool gatherFrames = p.scene.writeParticles || p.exporters->any();
    // The guard's counts and maxima are over all ranks (fluid/step_guard.h); its speed limit comes from each rank's
    // own particles' speeds, so the largest is taken.
    StepGuardSettings guardSettings = runGuardSettings(p.scene);
    guardSettings.maxSpeed = comm.max(guardSettings.maxSpeed);
    StepGuard guard(guardSettings);
    RunStatistics stats;
    int frames = 0;
    bool nan = false;
    std::string guardStop;
    GuardKind guardKind = GuardKind::None;
    const auto t0 = std::chrono::steady_clock::now();
    try {
        // Frame 1 is the start, frame k the state at (k − 1)/fps, as a run on one process numbers them; an end between
        // two frame times is stepped to but, as there, not written.
        for (int f = 1;; ++f) {
            const double frameTime = (f - 1) / p.scene.fps, target = std::min(end, frameTime);
            while (sim.time() < target - 1e-9 && guardStop.empty()) {
                sim.step(target);
                stats.add(sim.lastStep());
                if (energy) energy->afterStep(sim);
                // Every rank finds the same violation at the same step; the one holding the particle describes it.
                if (const GuardViolation g = guard.check(sim)) {
                    int holder = 0;
                    std::string text;
                    comm.anyRankFailed(g.heldHere, describeViolation(g, sim), &holder, &text);
                    guardStop = "rank " + std::to_string(holder) + ": " + text;
                    guardKind = g.kind;
                }
            }
            if (!guardStop.empty()) break;
            if (sim.diagnostics().nonFinite > 0) {  // collective: every rank stops at this frame
                nan = true;
                break;
            }
            if (sim.time() >= frameTime - 1e-9) {
                if (gatherFrames && gather.gather(comm, sim) && root) {
                    if (p.scene.writeParticles)
                        writeParticleFrame(gather.frame(), gather.frame().size(), sim.restDensity(), p.outDir, f);
                    const auto meshes = p.scene.rigid ? bodyPreviewMeshes(*p.scene.rigid) : std::vector<PreviewMesh>{};
                    p.exporters->writeFrame(gather.view(sim), sim.time(), p.outDir, f, meshes);
                }
                if (energy) energy->writeFrame(sim, f, root);
                if (bodies)
                    bodies->writeFrame(*p.scene.rigid, f, sim.time());
                else if (p.scene.rigid)
                    p.scene.rigid->restartAverages();
                frames = f;
            }
            if (sim.time() >= end - 1e-9) {
                if (root) p.exporters->finish(p.outDir);  // the preview's contact sheet
                break;
            }
            if (root && !opt.quiet)
                std::fprintf(stderr, "swirl: frame %d  t = %.4f s  %ld steps  %.1f ms/step\n", f, sim.time(), stats.steps,
                             1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
                                 double(std::max(1L, stats.steps)));
        }
    } catch (const std::exception& e) {
        // Only this rank may have met it (a write on rank 0, an allocation): end them all rather than hang.
        std::fprintf(stderr, "error: rank %d: %s\n", comm.rank(), e.what());
        comm.abort(kExitWriteFailed);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Diagnostics d = sim.diagnostics();
    const Json balance = balanceSummary(comm, sim, *p.distribution, wall, double(std::max(1L, stats.steps)));
    if (!guardStop.empty()) {
        if (root) std::cerr << "error: " << guardStop << "\nswirl: the " << frames << " frames written so far are kept in "
                            << p.outDir << "\n";
        return guardKind == GuardKind::NonFinite ? kExitNonFinite : kExitGuardStop;
    }
    if (nan) {
        if (root) std::cerr << "error: the simulation produced NaN or Inf by t = " << sim.time() << " s; the " << frames
                            << " frames written so far are kept in " << p.outDir << "\n";
        return kExitNonFinite;
    }
    if (root && !opt.summaryPath.empty()) {
        try {
            writeFileAtomically(opt.summaryPath, summary(p, stats, d, balance, comm.size(), threads, frames, wall).dump(2) + "\n");
        } catch (const std::exception& e) {
            std::cerr << "error: " << e.what() << "\n";
            return kExitWriteFailed;
        }
    }
    return kExitSuccess;
}

}  // namespace swirl
