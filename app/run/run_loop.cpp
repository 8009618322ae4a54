#include "app/run/run_loop.h"

#include "app/run/stop_signals.h"

#include "app/output/body_writer.h"
#include "app/output/energy_writer.h"
#include "app/output/probes.h"
#include "app/output/file_util.h"
#include "app/output/ply_writer.h"
#include "app/run/run_limits.h"
#include "coupling/rigid_coupling.h"
#include "fluid/step_guard.h"

#include <chrono>
#include <csignal>
#include <signal.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <unistd.h>

namespace swirl {

namespace {

class Progress {
public:
    Progress(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO)) {}

    void update(const Simulation& sim, double endTime, int frame, int frames, double wall, bool force) {
        if (quiet_) return;
        const double frac = endTime > 0 ? std::min(1.0, sim.time() / endTime) : 1.0;
        if (tty_) {
            if (!force && wall - lastPrint_ < 0.25) return;
        } else if (!force && frac < nextFraction_) {
            return;
        }
        lastPrint_ = wall;
        while (nextFraction_ <= frac) nextFraction_ += 0.1;
        const double stepsPerSecond = wall > 0 ? sim.stepCount() / wall : 0;
        const double eta = frac > 0 ? wall * (1 - frac) / frac : -1;
        const StepReport& r = sim.lastStep();
        char line[256];
        std::snprintf(line, sizeof line,
                      "t %.3f/%.3f s  frame %d/%d  %.1f steps/s  ETA %s  %zu particles  iters p %d d %d  "
                      "dt %.2g s",
                      sim.time(), endTime, frame, frames, stepsPerSecond, formatDuration(eta).c_str(),
                      sim.fluid().size(), r.pressureIterations, r.divergenceIterations, r.dt);
        if (tty_)
            std::fprintf(stderr, "\r%s\033[K", line);
        else
            std::fprintf(stderr, "%s\n", line);
    }
    void finish() {
        if (!quiet_ && tty_) std::fprintf(stderr, "\n");
    }

private:
    bool quiet_, tty_;
    double lastPrint_ = -1;
    double nextFraction_ = 0;
};

}  // namespace

std::string describeViolation(const GuardViolation& g, const Simulation& sim) {
    char where[320];
    std::snprintf(where, sizeof where,
                  "%s at step %ld, t = %.6g s: fluid particle %zu at (%.6g, %.6g, %.6g) m, v = (%.4g, %.4g, %.4g) m/s: ",
                  guardKindName(g.kind), g.step, g.time, g.particle, g.position[0], g.position[1], g.position[2],
                  g.velocity[0], g.velocity[1], g.velocity[2]);
    std::string hint;
    const auto& ts = sim.settings().timeStep;
    switch (g.kind) {
        case GuardKind::NonFinite: hint = "try a smaller simulation.time_step.max or cfl"; break;
        case GuardKind::LeftDomain:
            hint = "fluid leaked through a wall of a closed tank or out of simulation.domain; try a smaller "
                   "simulation.time_step.max or cfl, or a larger simulation.domain";
            break;
        case GuardKind::DensityBlowUp:
            hint = "the pressure solve diverged; try a smaller simulation.time_step.max or cfl, or a larger "
                   "simulation.pressure.max_iterations";
            break;
        case GuardKind::SpeedBlowUp:
            hint = "the fluid is running away (5x the fastest speed gravity, lids, emitters and bodies can drive); "
                   "try a smaller simulation.time_step.max or cfl; with micropolar in mode \"paper\", the default "
                   "\"bounded\" mode or a smaller effects.micropolar.transfer (docs/micropolar.md: the printed model "
                   "has a growing mode)";
            break;
        case GuardKind::TimeStepCollapse:
            char minStep[32];
            std::snprintf(minStep, sizeof minStep, "%g", ts.minStep);
            hint = std::string("the fluid moves too fast for simulation.time_step.min = ") + minStep +
                   " s; lower it, or find what accelerates the fluid";
            break;
        case GuardKind::None: break;
    }
    return std::string(where) + g.quantity + "; " + hint;
}

std::string nonFiniteStepError(const Simulation& sim) {
    const StepReport& r = sim.lastStep();
    if (std::isfinite(r.densityErrorPercent) && std::isfinite(r.divergenceErrorPercent) && std::isfinite(r.maxSpeed))
        return "";
    return "the simulation produced NaN or Inf at step " + std::to_string(sim.stepCount()) + ", t = " +
           std::to_string(sim.time()) + " s; try a smaller simulation.time_step.max or cfl";
}

namespace {

// diagnostic.ply: the offending particles (offender = 1) and their neighbors, written atomically; a failure
// to write it is reported but does not replace the guard's message or exit code.
void writeDiagnostic(const Simulation& sim, const GuardViolation& g, const std::string& outDir) {
    try {
        ensureWritableDirectory(outDir);
        const std::vector<std::size_t> particles = withNeighbors(sim, g.offenders);
        char comment[256];
        std::snprintf(comment, sizeof comment, "%s at step %ld, t = %.9g s, particle %zu", guardKindName(g.kind), g.step,
                      g.time, g.particle);
        const std::string path = (std::filesystem::path(outDir) / "diagnostic.ply").string();
        writeFileAtomically(path, encodeParticleSubsetPly(sim, particles, g.offenders.size(), comment));
        std::cerr << "swirl: wrote " << path << ": " << g.offenders.size() << " offending particles (offender = 1) and "
                  << particles.size() - g.offenders.size() << " neighbors\n";
    } catch (const std::exception& e) {
        std::cerr << "swirl: could not write the diagnostic file: " << e.what() << "\n";
    }
}

// One run from its first (or resumed) step to its end: a table of contents in run(), one stage per method.
class RunLoop {
public:
    explicit RunLoop(RunSession& rs);
    int run(const CheckpointFile* resume);

private:
    void announce() const;
    bool restore(const CheckpointFile& resume);
    void advance();
    void step(double target);
    void noteFirstLeaver() const;
    void writeFrame();
    std::string writeCheckpoint();
    void stopBySignal();
    void finishOutputs();
    void reportFailure(const std::exception& e);
    Json summary(const Diagnostics& d, double wallSeconds) const;
    void writeSummary(const Json& summary);
    void printSummary(const Json& summary, const Diagnostics& d, double wallSeconds) const;
    double wall() const {
        return wallBefore_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    }
    bool writesFrames() const { return scene_.writeParticles || scene_.writeBodies || rs_.exporters->any(); }

    RunSession& rs_;
    const RunOptions& opt_;
    BuiltScene& scene_;
    Simulation& sim_;
    const int frames_;  // frames in the whole run, the one at t = 0 included
    StageTimer::Id writeStage_{}, bodyStage_{}, energyStage_{}, probeStage_{}, checkpointStage_{};
    std::unique_ptr<BodyWriter> bodyWriter_;
    std::unique_ptr<EnergyWriter> energyWriter_;
    std::unique_ptr<ProbeWriter> probeWriter_;
    std::vector<PreviewMesh> bodyMeshes_;  // the previews draw the bodies where they are now
    RunStatistics stats_;
    Progress progress_;
    std::chrono::steady_clock::time_point t0_;
    double wallBefore_ = 0;  // s: wall time of the run before its checkpoint
    StepGuard guard_;        // run-time guards (fluid/step_guard.h)
    RunEstimate estimate_;   // before the first step (app/run/run_limits.h); the summary compares it with the run
    GuardViolation violation_;
    std::uint64_t sceneHash_ = 0;
    int frame_ = 0;  // frames written
    int exitCode_ = kExitSuccess;
    bool nan_ = false;
    bool checkpointTimed_ = false;
    double checkpointSeconds_ = 0;
    std::size_t checkpointBytes_ = 0;
    int checkpoints_ = 0;
    int stopSignal_ = 0;
    std::string checkpointPath_;
};

RunLoop::RunLoop(RunSession& rs)
    : rs_(rs),
      opt_(rs.opt),
      scene_(rs.scene),
      sim_(*rs.scene.simulation),
      frames_(1 + int(std::floor(rs.endTime * rs.scene.fps + 1e-9))),
      progress_(rs.opt.quiet),
      guard_(runGuardSettings(rs.scene)),
      estimate_(estimateRun(sim_, scene_.rigid, rs.endTime)) {
    if (!opt_.quiet) announce();
    writeStage_ = sim_.timer().add("write particles");
    if (scene_.writeBodies && scene_.rigid) {
        bodyWriter_ = std::make_unique<BodyWriter>(rs_.outDir, scene_.writeBodyMeshes);
        bodyStage_ = sim_.timer().add("write bodies");
    }
    if (scene_.writeEnergy) {
        energyWriter_ = std::make_unique<EnergyWriter>(rs_.outDir, scene_.energy, sim_);
        energyStage_ = sim_.timer().add("write energy");
    }
    if (scene_.probes.any()) {
        probeWriter_ = std::make_unique<ProbeWriter>(rs_.outDir, scene_.probes, sim_);
        probeStage_ = sim_.timer().add("probes");
    }
    t0_ = std::chrono::steady_clock::now();
}

int RunLoop::run(const CheckpointFile* resume) {
    if (resume && !restore(*resume)) return kExitBadInput;
    sceneHash_ = sceneHash(rs_.resolved);
    StopSignals stopSignals;
    try {
        if (!resume) writeFrame();  // frame 1 is the initial state at t = 0
        advance();
        if (stopSignal_)
            stopBySignal();
        else
            finishOutputs();
    } catch (const std::exception& e) {
        reportFailure(e);
    }
    progress_.finish();
    const double wallSeconds = wall();
    const Diagnostics d = sim_.diagnostics();
    const Json s = summary(d, wallSeconds);
    writeSummary(s);
    if (!opt_.quiet) printSummary(s, d, wallSeconds);
    return exitCode_;
}

void RunLoop::announce() const {
    std::fprintf(stderr, "swirl: %s: %zu fluid particles, %zu boundary particles, %dD, r = %g m, %d threads\n",
                 scene_.name.c_str(), sim_.fluid().size(), sim_.boundary().size(), sim_.dimension(),
                 sim_.settings().particleRadius, rs_.threads);
    if (scene_.removedOutsideTanks)
        std::fprintf(stderr, "swirl: removed %zu fluid particles outside the tanks (fluid.blocks reach beyond the "
                     "boundaries they are in)\n", scene_.removedOutsideTanks);
    if (scene_.removedInsideWalls)
        std::fprintf(stderr, "swirl: removed %zu fluid particles that started inside walls or obstacles\n",
                     scene_.removedInsideWalls);
    if (scene_.removedInsideBodies)
        std::fprintf(stderr, "swirl: removed %zu fluid particles that started inside rigid bodies\n",
                     scene_.removedInsideBodies);
    printRunEstimate(sim_, estimate_);
}

// The run's counters, guard, timers and per-run files as the checkpoint left them; false for a guard state
// this build cannot read.
bool RunLoop::restore(const CheckpointFile& resume) {
    const RunProgress& p = resume.progress;
    frame_ = p.frame;
    stats_ = p.stats;
    try {
        guard_.restoreState(p.guard);
    } catch (const std::invalid_argument& e) {
        std::cerr << "error: " << resume.path << ": " << e.what() << "\n";
        return false;
    }
    wallBefore_ = p.wallSeconds;
    sim_.timer().restore(p.timers);
    if (bodyWriter_) bodyWriter_->csv() = p.bodiesCsv;
    if (energyWriter_) energyWriter_->resume(frame_);
    if (probeWriter_) probeWriter_->resume(sim_.time());
    rs_.exporters->thumbnails() = p.thumbnails;
    if (!opt_.quiet)
        std::fprintf(stderr, "swirl: resuming from %s: step %ld, t = %.6g s, %d frames written\n", resume.path.c_str(),
                     sim_.stepCount(), sim_.time(), frame_);
    return true;
}

// Steps to the end time, landing exactly on frame times (the run may end between two frames, --end-time),
// until the end or a stop signal; a guard or a write failure throws.
void RunLoop::advance() {
    const double endTime = rs_.endTime;
    while (sim_.time() < endTime - 1e-9) {
        const double frameTime = frame_ / scene_.fps;
        const double target = std::min(frameTime, endTime);
        if (sim_.time() < target - 1e-9) step(target);
        if (sim_.time() >= frameTime - 1e-9) writeFrame();
        progress_.update(sim_, endTime, frame_, frames_, wall(), false);
        // Between steps, after the frame a step completed: the state a checkpoint can resume exactly.
        if (stopSignal()) {
            stopSignal_ = stopSignal();
            return;
        }
        if (rs_.checkpointEvery > 0 && sim_.stepCount() % rs_.checkpointEvery == 0 && sim_.time() < endTime - 1e-9)
            checkpointPath_ = writeCheckpoint();
    }
}

// One step and the checks after it: the guards, outflow, a solver that returned NaN.
void RunLoop::step(double target) {
    const double stepStart = sim_.time();
    sim_.step(target);
    const StepReport& r = sim_.lastStep();
    stats_.add(r);
    if (energyWriter_) energyWriter_->afterStep(sim_);
    if (probeWriter_) sim_.timer().time(probeStage_, [&] { probeWriter_->afterStep(sim_, stepStart); });
    violation_ = guard_.check(sim_);
    if (violation_) {
        nan_ = violation_.kind == GuardKind::NonFinite;
        throw std::runtime_error(describeViolation(violation_, sim_));
    }
    if (guard_.firstLeftThisStep() && !opt_.quiet) noteFirstLeaver();
    const std::string nonFinite = nonFiniteStepError(sim_);
    if (!nonFinite.empty()) {
        nan_ = true;
        throw std::runtime_error(nonFinite);
    }
}

void RunLoop::noteFirstLeaver() const {
    const Vec3d p = sim_.fluid().get<Vec3>("x")[guard_.firstLeaver()].cast<double>();
    std::fprintf(stderr, "%sswirl: note: step %ld, t = %.6g s: fluid particle %zu left the open domain at "
                 "(%.4g, %.4g, %.4g) m; outflow is counted, not an error\n",
                 isatty(STDERR_FILENO) ? "\n" : "",  // below the progress line
                 sim_.stepCount(), sim_.time(), guard_.firstLeaver(), p[0], p[1], p[2]);
}

void RunLoop::writeFrame() {
    ++frame_;
    const std::string& dir = rs_.outDir;
    if (scene_.writeParticles) sim_.timer().time(writeStage_, [&] { writeParticleFrame(sim_, dir, frame_); });
    if (bodyWriter_) sim_.timer().time(bodyStage_, [&] { bodyWriter_->writeFrame(*scene_.rigid, frame_, sim_.time()); });
    if (energyWriter_) sim_.timer().time(energyStage_, [&] { energyWriter_->writeFrame(sim_, frame_); });
    if (probeWriter_) sim_.timer().time(probeStage_, [&] { probeWriter_->write(); });
    if (scene_.rigid && rs_.exporters->any()) bodyMeshes_ = bodyPreviewMeshes(*scene_.rigid);
    rs_.exporters->writeFrame(sim_, dir, frame_, bodyMeshes_);  // times itself ("export vdb", "export preview")
}

// A checkpoint of the state after the last step (and its frame, if one was due); returns its path.
std::string RunLoop::writeCheckpoint() {
    if (!checkpointTimed_) checkpointStage_ = sim_.timer().add("write checkpoint"), checkpointTimed_ = true;
    std::string path;
    const auto c0 = std::chrono::steady_clock::now();
    sim_.timer().time(checkpointStage_, [&] {
        RunProgress p;
        p.run = rs_.record;
        p.frame = frame_;
        p.stats = stats_;
        p.guard = guard_.saveState();
        p.wallSeconds = wall();
        p.timers = sim_.timer().stages();
        if (bodyWriter_) p.bodiesCsv = bodyWriter_->csv();
        p.thumbnails = rs_.exporters->thumbnails();
        CheckpointHeader h;
        h.sceneHash = sceneHash_;
        h.threads = rs_.threads;
        const std::string bytes = encodeCheckpoint(h, p, sim_);
        checkpointBytes_ = bytes.size();
        path = writeCheckpointFile(rs_.outDir, sim_.stepCount(), bytes);
    });
    checkpointSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
    ++checkpoints_;
    return path;
}

void RunLoop::stopBySignal() {
    progress_.finish();
    checkpointPath_ = writeCheckpoint();
    if (probeWriter_) probeWriter_->write();  // the samples up to the checkpoint, which a resume keeps
    exitCode_ = stopSignal_ == SIGINT ? kExitInterrupted : kExitTerminated;
    std::fprintf(stderr,
                 "swirl: %s at step %ld, t = %.6g s: wrote checkpoint %s (%.1f MB in %.2f s); the %d frames written "
                 "so far are kept in %s\n       continue with: swirl resume %s\n",
                 stopSignal_ == SIGINT ? "interrupted (SIGINT)" : "terminated (SIGTERM)", sim_.stepCount(), sim_.time(),
                 checkpointPath_.c_str(), checkpointBytes_ / 1e6, checkpointSeconds_, frame_, rs_.outDir.c_str(),
                 rs_.outDir.c_str());
}

void RunLoop::finishOutputs() {
    progress_.update(sim_, rs_.endTime, frame_, frames_, wall(), true);
    rs_.exporters->finish(rs_.outDir);
    if (probeWriter_) sim_.timer().time(probeStage_, [&] { probeWriter_->finish(); });
}

// A guard, NaN or write failure: say what, keep what was written, point at the last checkpoint.
void RunLoop::reportFailure(const std::exception& e) {
    progress_.finish();
    std::cerr << "error: " << e.what() << "\n";
    if (violation_) writeDiagnostic(sim_, violation_, rs_.outDir);
    if (probeWriter_) {
        try {
            probeWriter_->write();  // the samples up to the failing step: what led to it
        } catch (const std::exception& w) {
            std::cerr << "error: " << w.what() << "\n";
        }
    }
    if (frame_ > 0 && writesFrames())
        std::cerr << "swirl: the " << frame_ - ((nan_ || violation_) ? 0 : 1) << " frames written so far are kept in "
                  << rs_.outDir << "\n";
    if (!checkpointPath_.empty())
        std::cerr << "swirl: the last checkpoint is " << checkpointPath_ << " (swirl resume " << rs_.outDir << ")\n";
    exitCode_ = nan_ ? kExitNonFinite : violation_ ? kExitGuardStop : kExitWriteFailed;
}

Json RunLoop::summary(const Diagnostics& d, double wallSeconds) const {
    Json s = makeSummary(scene_, stats_, d, wallSeconds, frame_, rs_.threads, nan_ || d.nonFinite > 0);
    s["particles_outside_domain_max"] = guard_.outsideMax();
    s["max_compression_percent"] = guard_.maxCompressionPercent();
    s["estimate"] = {{"memory_bytes", estimate_.memoryBytes}, {"resident_bytes_before_run", estimate_.residentBytes},
                     {"steps", estimate_.steps},
                     {"wall_seconds_2_cores", estimate_.wallSeconds}};
    s["guard_stop"] = violation_ ? Json{{"kind", guardKindName(violation_.kind)}, {"step", violation_.step},
                                        {"time", violation_.time}, {"particle", violation_.particle},
                                        {"quantity", violation_.quantity}}
                                 : Json();
    if (stopSignal_) {
        s["stopped_by_signal"] = stopSignal_ == SIGINT ? "SIGINT" : "SIGTERM";
        s["checkpoint"] = checkpointPath_;
    }
    return s;
}

void RunLoop::writeSummary(const Json& summary) {
    if (opt_.summaryPath.empty()) return;
    try {
        writeFileAtomically(opt_.summaryPath, summary.dump(2) + "\n");
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        if (!exitCode_) exitCode_ = kExitWriteFailed;
    }
}

void RunLoop::printSummary(const Json& summary, const Diagnostics& d, double wallSeconds) const {
    const RunStatistics& st = stats_;
    std::fprintf(stderr,
                 "swirl: %ld steps, %.3f s simulated in %.1f s (%.1f ms/step, %.2f us per particle-step)\n"
                 "       pressure iterations avg %.1f max %d, divergence avg %.1f max %d, "
                 "density error avg %.4f%% max %.4f%%\n"
                 "       peak memory %.1f MB; %d frames in %s\n",
                 st.steps, sim_.time(), wallSeconds, summary["ms_per_step"].get<double>(),
                 summary["us_per_particle_step"].get<double>(), summary["pressure_iterations"]["avg"].get<double>(),
                 st.pressureIterationsMax, summary["divergence_iterations"]["avg"].get<double>(),
                 st.divergenceIterationsMax, summary["density_error_percent"]["avg"].get<double>(), st.densityErrorMax,
                 peakMemoryBytes() / 1e6, frame_, writesFrames() ? rs_.outDir.c_str() : "(no outputs requested)");
    for (auto& stage : sim_.timer().stages())
        if (stage.name.rfind("export ", 0) == 0 && stage.calls)
            std::fprintf(stderr, "       %s: %.2f s (%.0f ms per call)\n", stage.name.c_str(), stage.seconds,
                         1000 * stage.seconds / stage.calls);
    if (checkpoints_ && !stopSignal_)
        std::fprintf(stderr, "       %d checkpoints (%.1f MB, last written in %.2f s), the last: %s\n", checkpoints_,
                     checkpointBytes_ / 1e6, checkpointSeconds_, checkpointPath_.c_str());
    if (st.pressureCappedSteps)
        std::fprintf(stderr, "       %ld steps hit the pressure iteration cap (simulation.pressure.max_iterations)\n",
                     st.pressureCappedSteps);
    if (st.limitedCompressionSteps)
        std::fprintf(stderr, "       %ld steps left part of a particle's compression for the next steps (a particle "
                             "squeezed under a landing body; simulation.pressure.correction_speed_share)\n",
                     st.limitedCompressionSteps);
    if (st.cgFallbackSteps)
        std::fprintf(stderr, "       %ld steps had a CG pressure solve diverge and finished it with Jacobi "
                             "(a box full of fluid; simulation.pressure.iteration = \"jacobi\" avoids the retry)\n",
                     st.cgFallbackSteps);
    if (d.outsideDomain || guard_.outsideMax())
        std::fprintf(stderr, "       %zu particles ended outside the domain (at most %zu during the run)\n",
                     d.outsideDomain, guard_.outsideMax());
    if (sim_.emittedParticles() || sim_.removedParticles())
        std::fprintf(stderr, "       %zu particles emitted, %zu removed by sinks\n", sim_.emittedParticles(),
                     sim_.removedParticles());
}

}  // namespace

int runSession(RunSession& session, const CheckpointFile* resume) {
    RunLoop loop(session);
    return loop.run(resume);
}

}  // namespace swirl
