#include "app/run/distributed_run.h"

#include "app/exit_codes.h"
#include "app/output/body_writer.h"
#include "app/output/energy_writer.h"
#include "app/output/frame_outputs.h"
#include "app/output/probes.h"
#include "app/output/file_util.h"
#include "app/output/ply_writer.h"
#include "app/run/checkpoint.h"
#include "app/run/run_limits.h"
#include "app/run/run_loop.h"
#include "app/run/run_statistics.h"
#include "app/run/stop_signals.h"
#include "app/scene/scene.h"
#include "distributed/communicator.h"
#include "distributed/mpi_distribution.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>

namespace swirl {

namespace {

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
        // In id order: the scene's particles first, in scene order, then an emitter's in the order they came in
        // (a sink leaves gaps in the ids, not in the frame).
        order_.resize(total);
        for (std::size_t k = 0; k < total; ++k) {
            std::memcpy(&order_[k].first, all.data() + k * record, 8);
            order_[k].second = k;
        }
        std::sort(order_.begin(), order_.end());
        for (std::size_t i = 0; i < total; ++i) {
            const unsigned char* r = all.data() + order_[i].second * record;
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
    std::vector<std::pair<std::uint64_t, std::size_t>> order_;  // (id, record), sorted
};

struct Prepared {
    std::unique_ptr<MpiDistribution> distribution;
    Json resolved;  // the scene after --set, whose hash checkpoints carry
    BuiltScene scene;
    std::unique_ptr<FrameOutputs> exporters;  // VDB and previews, written by rank 0 from the gathered particles
    std::string outDir;
};

// The scene built on every rank, its outputs checked, and with `resume` the simulation restored from this rank's
// checkpoint; an error is every rank's (rank 0 says it).
int prepare(const Communicator& comm, const RunOptions& opt, Prepared& p, const CheckpointFile* resume) {
    const bool root = comm.rank() == 0;
    std::string error;
    int code = kExitSuccess;
    try {
        p.distribution = std::make_unique<MpiDistribution>(comm);
        p.resolved = loadScene(opt.scenePath, opt.overrides);
        p.scene = buildScene(p.resolved, opt.scenePath, p.distribution.get());
        p.outDir = opt.outDir.empty() ? "out/" + std::filesystem::path(opt.scenePath).stem().string() : opt.outDir;
        p.exporters = std::make_unique<FrameOutputs>(p.scene.outputs, *p.scene.simulation, p.scene.name, opt.scenePath, p.scene.tanks);
        if (resume) {
            checkSceneMatches(*resume, p.resolved, opt.scenePath);
            restoreSimulation(*resume, *p.scene.simulation);
            p.scene.simulation->restoreDistributedState(resume->progress.run["partition"].get<std::vector<std::uint64_t>>());
        }
        if (root && (p.scene.writeParticles || p.scene.writeBodies || p.scene.writeEnergy || p.exporters->any() ||
                     p.scene.probes.any() || !opt.summaryPath.empty())) {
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
    s["removed_fluid_particles"] = p.scene.removedOutsideTanks + p.scene.removedInsideWalls;
    s["removed_inside_bodies"] = p.scene.removedInsideBodies;
    s["emitted_particles"] = sim.emittedParticles();  // over all ranks (every rank counts each layer)
    s["sunk_particles"] = sim.removedParticles();     // summed over the ranks
    s["steps"] = stats.steps;
    s["frames_written"] = p.scene.writeParticles ? frames : 0;
    s["simulated_seconds"] = sim.time();
    s["wall_seconds"] = wall;
    s["ms_per_step"] = 1e3 * wall / steps;
    s["us_per_particle_step"] = 1e6 * wall / steps / std::max(1.0, sim.totalFluidCount());
    s["pressure_iterations"] = {{"avg", double(stats.pressureIterationsSum) / steps}, {"max", stats.pressureIterationsMax}};
    s["limited_compression_steps"] = stats.limitedCompressionSteps;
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

namespace {

// Rank R of N keeps its own checkpoints in OUT/rank<R>of<N>/ (checkpoint.<step>.swck, the last two): every rank
// writes its owned particles at the same steps, so no rank holds another's, and a resume reads its own.
std::string rankCheckpointDir(const std::string& outDir, const Communicator& comm) {
    return (std::filesystem::path(outDir) / ("rank" + std::to_string(comm.rank()) + "of" + std::to_string(comm.size()))).string();
}

// The run loop on every rank: frames, checkpoints, guards; rank 0 writes the files.
class DistributedRun {
public:
    DistributedRun(const Communicator& comm, Prepared& p, const RunOptions& opt, int threads, double end, long checkpointEvery,
                   Json record)
        : comm_(comm), root_(comm.rank() == 0), p_(p), opt_(opt), sim_(*p.scene.simulation), threads_(threads), end_(end),
          checkpointEvery_(checkpointEvery), record_(std::move(record)), gather_(sim_), guard_(guardSettings()) {
        // The bodies move identically on every rank (the fluid's forces on them are summed in rank order before
        // Bullet steps), so rank 0 writes them; the others restart their frame averages as its writer does.
        if (root_ && p.scene.writeBodies && p.scene.rigid) bodies_ = std::make_unique<BodyWriter>(p.outDir, p.scene.writeBodyMeshes);
        // energy.csv: every rank takes part in its sums, rank 0 writes it.
        if (p.scene.writeEnergy) energy_ = std::make_unique<EnergyWriter>(p.outDir, p.scene.energy, sim_);
        // Probes: every rank samples its own particles (the sums are over the ranks), rank 0 writes the CSVs.
        if (p.scene.probes.any()) probes_ = std::make_unique<ProbeWriter>(p.outDir, p.scene.probes, sim_);
        gatherFrames_ = p.scene.writeParticles || p.exporters->any();
    }

    int run(const CheckpointFile* resume) {
        if (resume) restore(*resume);
        if (root_ && !opt_.quiet) announce(resume);
        t0_ = std::chrono::steady_clock::now();
        const StopSignals signals;
        try {
            advance();
            if (stopSignal_) stopBySignal();
        } catch (const std::exception& e) {
            // Only this rank may have met it (a write on rank 0, an allocation): end them all rather than hang.
            std::fprintf(stderr, "error: rank %d: %s\n", comm_.rank(), e.what());
            comm_.abort(kExitWriteFailed);
        }
        return finish();
    }

private:
    // The guard's counts and maxima are over all ranks (fluid/step_guard.h); its speed limit comes from each rank's
    // own particles' speeds, so the largest is taken.
    StepGuardSettings guardSettings() const {
        StepGuardSettings g = runGuardSettings(p_.scene);
        g.maxSpeed = comm_.max(g.maxSpeed);
        return g;
    }

    void announce(const CheckpointFile* resume) const {
        std::fprintf(stderr, "swirl: %s: %.0f fluid particles, %zu boundary particles, %dD, r = %g m, %d MPI ranks x %d threads\n",
                     p_.scene.name.c_str(), sim_.totalFluidCount(), sim_.boundary().size(), sim_.dimension(),
                     sim_.settings().particleRadius, comm_.size(), threads_);
        if (resume)
            std::fprintf(stderr, "swirl: resuming from %s (and the other ranks' own): step %ld, t = %.6g s, %d frames written\n",
                         resume->path.c_str(), sim_.stepCount(), sim_.time(), frames_);
    }

    // The loop's counters and rank 0's per-run files as the checkpoint left them (the simulation is restored).
    void restore(const CheckpointFile& file) {
        const RunProgress& r = file.progress;
        frames_ = r.frame;
        stats_ = r.stats;
        guard_.restoreState(r.guard);
        wallBefore_ = r.wallSeconds;
        stepsBefore_ = r.stats.steps;
        if (bodies_) bodies_->csv() = r.bodiesCsv;
        if (energy_ && root_) energy_->resume(frames_);
        if (probes_ && root_) probes_->resume(sim_.time());
        p_.exporters->thumbnails() = r.thumbnails;
    }

    // Frame 1 is the start, frame k the state at (k − 1)/fps, as a run on one process numbers them; an end between
    // two frame times is stepped to but, as there, not written.
    void advance() {
        for (int f = frames_ + 1;; ++f) {
            const double frameTime = (f - 1) / p_.scene.fps, target = std::min(end_, frameTime);
            while (sim_.time() < target - 1e-9 && guardStop_.empty() && !stopSignal_) step(target);
            if (!guardStop_.empty() || stopSignal_) return;
            if (sim_.diagnostics().nonFinite > 0) {  // collective: every rank stops at this frame
                nan_ = true;
                return;
            }
            if (sim_.time() >= frameTime - 1e-9) writeFrame(f);
            if (sim_.time() >= end_ - 1e-9) {
                if (root_) p_.exporters->finish(p_.outDir);  // the preview's contact sheet
                if (root_ && probes_) probes_->finish();  // the CSVs, the gnuplot script and the plots
                return;
            }
            if (root_ && !opt_.quiet)
                std::fprintf(stderr, "swirl: frame %d  t = %.4f s  %ld steps  %.1f ms/step\n", f, sim_.time(), stats_.steps,
                             1e3 * wall() / double(std::max(1L, stats_.steps)));
        }
    }

    void step(double target) {
        const double stepStart = sim_.time();
        sim_.step(target);
        stats_.add(sim_.lastStep());
        if (energy_) energy_->afterStep(sim_);
        if (probes_) probes_->afterStep(sim_, stepStart);  // collective when a sample is due
        // Every rank finds the same violation at the same step; the one holding the particle describes it.
        if (const GuardViolation g = guard_.check(sim_)) {
            int holder = 0;
            std::string text;
            comm_.anyRankFailed(g.heldHere, describeViolation(g, sim_), &holder, &text);
            guardStop_ = "rank " + std::to_string(holder) + ": " + text;
            guardKind_ = g.kind;
            return;
        }
        if (checkpointEvery_ > 0 && sim_.stepCount() % checkpointEvery_ == 0 && sim_.time() < end_ - 1e-9) writeCheckpoint();
        // A signal reaches the ranks at different steps (mpirun forwards it to each; a batch system signals each
        // task): the largest over the ranks, after every step, stops them all after the same one.
        stopSignal_ = int(comm_.max(double(stopSignal())));
    }

    // After SIGINT/SIGTERM: a checkpoint of the state after the last step on every rank, then the exit code.
    void stopBySignal() {
        writeCheckpoint();
        if (probes_ && root_) probes_->write();  // the samples up to the checkpoint, which a resume keeps
        if (root_)
            std::fprintf(stderr,
                         "swirl: %s at step %ld, t = %.6g s: every rank wrote its checkpoint in %s/rank<R>of%d/; the %d "
                         "frames written so far are kept\n       continue with: mpirun -np %d swirl resume %s\n",
                         stopSignal_ == SIGINT ? "interrupted (SIGINT)" : "terminated (SIGTERM)", sim_.stepCount(),
                         sim_.time(), p_.outDir.c_str(), comm_.size(), frames_, comm_.size(), p_.outDir.c_str());
    }

    void writeFrame(int f) {
        if (gatherFrames_ && gather_.gather(comm_, sim_) && root_) {
            if (p_.scene.writeParticles)
                writeParticleFrame(gather_.frame(), gather_.frame().size(), sim_.restDensity(), p_.outDir, f);
            const auto meshes = p_.scene.rigid ? bodyPreviewMeshes(*p_.scene.rigid) : std::vector<PreviewMesh>{};
            p_.exporters->writeFrame(gather_.view(sim_), sim_.time(), p_.outDir, f, meshes);
        }
        if (energy_) energy_->writeFrame(sim_, f, root_);
        if (probes_ && root_) probes_->write();
        if (bodies_)
            bodies_->writeFrame(*p_.scene.rigid, f, sim_.time());
        else if (p_.scene.rigid)
            p_.scene.rigid->restartAverages();
        frames_ = f;
    }

    // Every rank writes its own checkpoint of the state after this step: its owned particles, the simulation's
    // clock and effects (the same on every rank), the partition's cuts and the loop's counters.
    void writeCheckpoint() {
        RunProgress r;
        r.run = record_;
        r.run["ranks"] = comm_.size();
        r.run["rank"] = comm_.rank();
        r.run["partition"] = sim_.distribution()->saveState();
        r.frame = frames_;
        r.stats = stats_;
        r.guard = guard_.saveState();
        r.wallSeconds = wall();
        if (bodies_) r.bodiesCsv = bodies_->csv();
        r.thumbnails = p_.exporters->thumbnails();
        CheckpointHeader h;
        h.sceneHash = sceneHash_;
        h.threads = threads_;
        writeCheckpointFile(rankCheckpointDir(p_.outDir, comm_), sim_.stepCount(), encodeCheckpoint(h, r, sim_));
        comm_.max(0.0);  // every rank's file is complete before any rank steps on
    }

    int finish() {
        if (stopSignal_) return stopSignal_ == SIGINT ? kExitInterrupted : kExitTerminated;
        const double wallSeconds = wall();
        const Diagnostics d = sim_.diagnostics();
        // The balance figures are this process's traffic since it started (a resumed run: since the resume).
        const Json balance = balanceSummary(comm_, sim_, *p_.distribution, wall() - wallBefore_,
                                            double(std::max(1L, stats_.steps - stepsBefore_)));
        if (!guardStop_.empty()) {
            if (root_) std::cerr << "error: " << guardStop_ << "\nswirl: the " << frames_ << " frames written so far are kept in "
                                 << p_.outDir << "\n";
            return guardKind_ == GuardKind::NonFinite ? kExitNonFinite : kExitGuardStop;
        }
        if (nan_) {
            if (root_) std::cerr << "error: the simulation produced NaN or Inf by t = " << sim_.time() << " s; the " << frames_
                                 << " frames written so far are kept in " << p_.outDir << "\n";
            return kExitNonFinite;
        }
        if (root_ && !opt_.summaryPath.empty()) {
            try {
                writeFileAtomically(opt_.summaryPath,
                                    summary(p_, stats_, d, balance, comm_.size(), threads_, frames_, wallSeconds).dump(2) + "\n");
            } catch (const std::exception& e) {
                std::cerr << "error: " << e.what() << "\n";
                return kExitWriteFailed;
            }
        }
        return kExitSuccess;
    }

    double wall() const { return wallBefore_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

    const Communicator& comm_;
    const bool root_;
    Prepared& p_;
    const RunOptions& opt_;
    Simulation& sim_;
    const int threads_;
    const double end_;
    const long checkpointEvery_;
    const Json record_;
    const std::uint64_t sceneHash_ = sceneHash(p_.resolved);
    FrameGather gather_;
    StepGuard guard_;
    std::unique_ptr<BodyWriter> bodies_;
    std::unique_ptr<EnergyWriter> energy_;
    std::unique_ptr<ProbeWriter> probes_;
    bool gatherFrames_ = false;
    RunStatistics stats_;
    int frames_ = 0;
    bool nan_ = false;
    int stopSignal_ = 0;  // SIGINT or SIGTERM, on every rank after the same step
    std::string guardStop_;
    GuardKind guardKind_ = GuardKind::None;
    double wallBefore_ = 0;  // s, and steps, before the checkpoint a resumed run started from
    long stepsBefore_ = 0;
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

int threadsPerRank(const Communicator& comm, int asked) {
    return asked > 0 ? asked : std::max(1, tbb::info::default_concurrency() / comm.size());
}

}  // namespace

int runDistributedScene(const RunOptions& opt) {
    const Communicator& comm = Communicator::world();
    const int threads = threadsPerRank(comm, opt.threads);
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    Prepared p;
    if (const int code = prepare(comm, opt, p, nullptr); code != kExitSuccess) return code;
    const double end = opt.endTime >= 0 ? opt.endTime : p.scene.endTime;
    const long every = opt.checkpointEvery >= 0 ? opt.checkpointEvery : p.scene.checkpointEvery;
    const Json record = encodeRunRecord({opt.scenePath, opt.overrides, end, opt.summaryPath, every});
    return DistributedRun(comm, p, opt, threads, end, every, record).run(nullptr);
}

int resumeDistributedRun(const ResumeOptions& resume) {
    const Communicator& comm = Communicator::world();
    // Each rank's newest checkpoint, then the newest step every rank has (a crash while the ranks wrote leaves some a
    // step ahead; the rotation keeps each rank's previous one).
    CheckpointFile file;
    RunOptions opt;
    std::string error;
    long step = -1;
    const std::string dir = rankCheckpointDir(resume.path, comm);
    try {
        file = readCheckpoint(findCheckpoint(dir));
        step = file.step;
    } catch (const std::exception& e) {
        error = e.what();
    }
    int failing = -1;
    std::string message;
    if (comm.anyRankFailed(!error.empty(), error, &failing, &message)) {
        if (comm.rank() == 0)
            std::cerr << "error: rank " << failing << ": " << message << " (a run on " << comm.size() << " ranks keeps rank R's "
                      << "checkpoints in " << resume.path << "/rank<R>of" << comm.size() << "/: resume on as many ranks as wrote them)\n";
        return kExitBadInput;
    }
    step = -long(comm.max(-double(step)));  // the smallest newest step
    try {
        if (file.step != step) file = readCheckpoint(checkpointPath(dir, step));  // this rank is a step ahead
        const Json& rank = file.progress.run;
        if (!rank.contains("ranks") || rank["ranks"].get<int>() != comm.size() || rank.value("rank", -1) != comm.rank())
            throw CheckpointError(file.path + ": not rank " + std::to_string(comm.rank()) + " of " + std::to_string(comm.size()) +
                                  "'s checkpoint");
        const RunRecord rec = decodeRunRecord(file, resume.scenePath);
        opt.scenePath = rec.scenePath;
        opt.overrides = rec.overrides;
        opt.summaryPath = rec.summaryPath;
        opt.endTime = rec.endTime;
        opt.checkpointEvery = rec.checkpointEvery;
        opt.outDir = resume.path;
        opt.quiet = resume.quiet;
        opt.threads = resume.threads > 0 ? resume.threads : file.header.threads;
    } catch (const std::exception& e) {
        error = e.what();
    }
    if (comm.anyRankFailed(!error.empty(), error, &failing, &message)) {
        if (comm.rank() == 0) std::cerr << "error: rank " << failing << ": " << message << "\n";
        return kExitBadInput;
    }
    const int threads = threadsPerRank(comm, opt.threads);
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
    Prepared p;
    if (const int code = prepare(comm, opt, p, &file); code != kExitSuccess) return code;
    Json record = file.progress.run;
    for (const char* key : {"ranks", "rank", "partition"}) record.erase(key);
    return DistributedRun(comm, p, opt, threads, opt.endTime, opt.checkpointEvery, record).run(&file);
}

}  // namespace swirl
