#include "app/run/runner.h"

#include "app/run/run_limits.h"

#include "app/output/body_writer.h"
#include "app/run/checkpoint.h"

#include "app/output/energy_writer.h"
#include "app/output/file_util.h"
#include "app/output/frame_outputs.h"
#include "app/output/ply_writer.h"
#include "coupling/rigid_coupling.h"
#include "fluid/step_guard.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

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

void RunStatistics::add(const StepReport& r) {
    ++steps;
    pressureIterationsSum += r.pressureIterations;
    divergenceIterationsSum += r.divergenceIterations;
    pressureIterationsMax = std::max(pressureIterationsMax, r.pressureIterations);
    divergenceIterationsMax = std::max(divergenceIterationsMax, r.divergenceIterations);
    densityErrorSum += r.densityErrorPercent;
    densityErrorMax = std::max(densityErrorMax, r.densityErrorPercent);
    divergenceErrorSum += r.divergenceErrorPercent;
    divergenceErrorMax = std::max(divergenceErrorMax, r.divergenceErrorPercent);
    pressureCappedSteps += r.pressureCapped;
    divergenceCappedSteps += r.divergenceCapped;
    cgFallbackSteps += (r.pressureFellBack || r.divergenceFellBack);
    minDt = std::min(minDt, r.dt);
    maxDt = std::max(maxDt, r.dt);
}

Json makeSummary(const BuiltScene& scene, const RunStatistics& st, const Diagnostics& d, double wallSeconds,
                 int framesWritten, int threads, bool nanDetected) {
    const Simulation& sim = *scene.simulation;
    const double steps = std::max<long>(1, st.steps);
    Json s;
    s["scene"] = scene.name;
    s["dimension"] = sim.dimension();
    s["particle_radius"] = sim.settings().particleRadius;
    s["fluid_particles"] = sim.fluid().size();
    s["boundary_particles"] = sim.boundary().size();
    s["removed_fluid_particles"] = scene.removedOutsideTanks + scene.removedInsideWalls;  // the two below
    s["removed_outside_tanks"] = scene.removedOutsideTanks;
    s["removed_inside_walls"] = scene.removedInsideWalls;
    s["removed_inside_bodies"] = scene.removedInsideBodies;
    s["emitted_particles"] = sim.emittedParticles();  // by emitters during the run
    s["sunk_particles"] = sim.removedParticles();     // removed by sinks during the run
    s["threads"] = threads;
    s["steps"] = st.steps;
    s["frames_written"] = framesWritten;
    s["simulated_seconds"] = sim.time();
    s["wall_seconds"] = wallSeconds;
    s["ms_per_step"] = 1000.0 * wallSeconds / steps;
    s["us_per_particle_step"] = 1e6 * wallSeconds / steps / std::max<std::size_t>(1, sim.fluid().size());
    s["time_step_seconds"] = {{"min", st.steps ? st.minDt : 0.0}, {"max", st.maxDt}};
    Json phases = Json::object();
    // Effects that join several stages (micropolar: accelerations and velocity filter) appear once, summed.
    for (auto& stage : sim.timer().stages()) phases[stage.name] = phases.value(stage.name, 0.0) + stage.seconds;
    s["phase_seconds"] = phases;
    s["pressure_iterations"] = {{"avg", st.pressureIterationsSum / steps}, {"max", st.pressureIterationsMax}};
    s["divergence_iterations"] = {{"avg", st.divergenceIterationsSum / steps}, {"max", st.divergenceIterationsMax}};
    s["density_error_percent"] = {{"avg", st.densityErrorSum / steps}, {"max", st.densityErrorMax}};
    s["divergence_error_percent"] = {{"avg", st.divergenceErrorSum / steps}, {"max", st.divergenceErrorMax}};
    s["pressure_capped_steps"] = st.pressureCappedSteps;
    s["divergence_capped_steps"] = st.divergenceCappedSteps;
    s["pressure_cg_fallback_steps"] = st.cgFallbackSteps;
    s["kinetic_energy"] = d.kineticEnergy;
    s["potential_energy"] = d.potentialEnergy;
    s["linear_momentum"] = {d.linearMomentum[0], d.linearMomentum[1], d.linearMomentum[2]};
    s["max_speed"] = d.maxSpeed;
    s["simulation_memory_bytes"] = sim.memoryBytes();
    s["peak_memory_bytes"] = peakMemoryBytes();
    s["peak_memory_bytes_per_fluid_particle"] = double(peakMemoryBytes()) / std::max<std::size_t>(1, sim.fluid().size());
    s["nan_detected"] = nanDetected;
    s["particles_outside_domain"] = d.outsideDomain;
    return s;
}

namespace {

std::string formatDuration(double s) {
    char buf[32];
    if (!std::isfinite(s) || s < 0) return "?";
    if (s < 60)
        std::snprintf(buf, sizeof buf, "%.0fs", s);
    else if (s < 3600)
        std::snprintf(buf, sizeof buf, "%dm%02ds", int(s / 60), int(s) % 60);
    else
        std::snprintf(buf, sizeof buf, "%dh%02dm", int(s / 3600), int(s / 60) % 60);
    return buf;
}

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

// What the user just started, before the first step: memory from the allocated stores plus the neighbour
// lists the first search will build, and time from the step count at the CFL step of the scene's speed
// scale (app/run/run_limits.h), at the per-particle cost measured on the benchmark scenes (docs/performance.md). An
// order-of-magnitude figure; the progress line's ETA takes over once steps run.
void printRunEstimate(const Simulation& sim, const RigidCoupling* rigid, double endTime) {
    const int dim = sim.dimension();
    const double n = double(sim.fluid().size());
    // ~33 fluid and ~10 boundary neighbours per particle in 3D (11 and 4 in 2D), 8 bytes each (id + ∇W factor).
    const double pairs = n * (dim == 3 ? 43.0 : 15.0);
    const double bytes = double(sim.memoryBytes()) + 8.0 * pairs;
    const double speed = sceneSpeedScale(sim, rigid);
    const auto& ts = sim.settings().timeStep;
    if (ts.maxStep > longestStableStep(sim))
        std::fprintf(stderr,
                     "swirl: warning: simulation.time_step.max = %g s is long for r = %g m under gravity: fluid columns "
                     "gained energy or exploded above about 0.2 sqrt(r/g) = %.2g s in our measurements (docs/status.md, Known limits); "
                     "consider --set simulation.time_step.max=%.2g\n",
                     ts.maxStep, sim.settings().particleRadius, longestStableStep(sim), longestStableStep(sim));
    if (sim.diffusionStepLimit() < ts.minStep)
        std::fprintf(stderr,
                     "swirl: warning: the viscosity needs time steps of at most %.3g s (simulation.time_step.viscous "
                     "(2r)^2 / nu) but simulation.time_step.min = %g s: steps at the minimum may be unstable; lower "
                     "the viscosity, raise the particle radius or lower simulation.time_step.min\n",
                     sim.diffusionStepLimit(), ts.minStep);
    const double dt = sim.stableStep(speed);
    const double steps = endTime / dt;
    // Measured on 2 cores: 0.8 µs on the dam-break bench (6 pressure iterations), 2–3 µs in scenes with bodies
    // and ~15–25 iterations; 1.5 µs in 2D (fewer neighbours, more iterations).
    const double usPerParticleStep = dim == 3 ? 2.0 : 1.5;
    const double seconds = steps * n * usPerParticleStep * 1e-6;
    std::fprintf(stderr, "swirl: estimate: %.0f MB, ~%.0f steps, ~%s on 2 cores (the progress line's ETA refines it)\n",
                 bytes / 1e6, steps, formatDuration(seconds).c_str());
}

// The stop message of a guard: what, where, when, and what to try.
static std::string describeViolation(const GuardViolation& g, const Simulation& sim) {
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

// diagnostic.ply: the offending particles (offender = 1) and their neighbours, written atomically; a failure
// to write it is reported but does not replace the guard's message or exit code.
static void writeDiagnostic(const Simulation& sim, const GuardViolation& g, const std::string& outDir) {
    try {
        ensureWritableDirectory(outDir);
        const std::vector<std::size_t> particles = withNeighbours(sim, g.offenders);
        char comment[256];
        std::snprintf(comment, sizeof comment, "%s at step %ld, t = %.9g s, particle %zu", guardKindName(g.kind), g.step,
                      g.time, g.particle);
        const std::string path = (std::filesystem::path(outDir) / "diagnostic.ply").string();
        writeFileAtomically(path, encodeParticleSubsetPly(sim, particles, g.offenders.size(), comment));
        std::cerr << "swirl: wrote " << path << ": " << g.offenders.size() << " offending particles (offender = 1) and "
                  << particles.size() - g.offenders.size() << " neighbours\n";
    } catch (const std::exception& e) {
        std::cerr << "swirl: could not write the diagnostic file: " << e.what() << "\n";
    }
}

namespace {

// The signal that asked the run to stop (0: none). Set by the handler, read between steps.
volatile std::sig_atomic_t g_stopSignal = 0;
extern "C" void onStopSignal(int signal) { g_stopSignal = signal; }

// SIGINT and SIGTERM stop the run after the current step, with a checkpoint, for as long as the run lasts.
// SA_RESETHAND: a second Ctrl-C while the checkpoint is written kills the process at once.
struct StopSignals {
    struct sigaction oldInt {}, oldTerm {};
    StopSignals() {
        g_stopSignal = 0;
        struct sigaction sa {};
        sa.sa_handler = onStopSignal;
        sigemptyset(&sa.sa_mask);
        sa.sa_flags = SA_RESETHAND;
        sigaction(SIGINT, &sa, &oldInt);
        sigaction(SIGTERM, &sa, &oldTerm);
    }
    ~StopSignals() {
        sigaction(SIGINT, &oldInt, nullptr);
        sigaction(SIGTERM, &oldTerm, nullptr);
    }
};

// A run ready to step: the scene, where it writes, and how it was started (recorded in its checkpoints).
struct RunSession {
    RunOptions opt;
    Json resolved;
    BuiltScene scene;
    std::unique_ptr<FrameOutputs> exporters;
    std::string outDir;
    int threads = 1;
    double endTime = 0;
    long checkpointEvery = 0;
    Json record;  // RunProgress::run
};

std::string absolutePath(const std::string& p) {
    return p.empty() ? p : std::filesystem::absolute(p).lexically_normal().string();
}

int executeRun(RunSession& rs, const CheckpointFile* resume);

}  // namespace

int runScene(const RunOptions& opt) {
    std::unique_ptr<tbb::global_control> threadLimit;
    if (opt.threads > 0)
        threadLimit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
    RunSession rs;
    rs.opt = opt;
    rs.threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
    try {
        rs.resolved = loadScene(opt.scenePath, opt.overrides);
        rs.scene = buildScene(rs.resolved, opt.scenePath);
        rs.outDir = opt.outDir.empty() ? "out/" + std::filesystem::path(opt.scenePath).stem().string() : opt.outDir;
        rs.exporters = std::make_unique<FrameOutputs>(rs.scene.outputs, *rs.scene.simulation, rs.scene.name, opt.scenePath);
        if (rs.scene.writeParticles || rs.scene.writeBodies || rs.scene.writeEnergy || rs.exporters->any() ||
            !opt.summaryPath.empty())
            ensureWritableDirectory(rs.outDir);
        if (!opt.summaryPath.empty()) {
            const auto parent = std::filesystem::path(opt.summaryPath).parent_path();
            if (!parent.empty()) ensureWritableDirectory(parent.string());
        }
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitBadInput;
    }
    rs.endTime = opt.endTime >= 0 ? opt.endTime : rs.scene.endTime;
    rs.checkpointEvery = opt.checkpointEvery >= 0 ? opt.checkpointEvery : rs.scene.checkpointEvery;
    rs.record = {{"scene", absolutePath(opt.scenePath)},
                 {"overrides", opt.overrides},
                 {"end_time", rs.endTime},
                 {"summary", absolutePath(opt.summaryPath)},
                 {"checkpoint_every", rs.checkpointEvery}};
    return executeRun(rs, nullptr);
}

int resumeRun(const ResumeOptions& opt) {
    CheckpointFile file;
    RunSession rs;
    try {
        file = readCheckpoint(findCheckpoint(opt.path));
        const Json& rec = file.progress.run;
        if (!rec.contains("scene") || !rec.contains("overrides") || !rec.contains("end_time"))
            throw CheckpointError(file.path + ": the checkpoint's run record is incomplete");
        rs.opt.scenePath = opt.scenePath.empty() ? rec["scene"].get<std::string>() : opt.scenePath;
        rs.opt.overrides = rec["overrides"].get<std::vector<std::string>>();
        rs.opt.summaryPath = rec.value("summary", std::string());
        rs.opt.quiet = opt.quiet;
        rs.endTime = rec["end_time"].get<double>();
        rs.checkpointEvery = rec.value("checkpoint_every", 0L);
        rs.record = rec;
        rs.record["scene"] = absolutePath(rs.opt.scenePath);
        rs.resolved = loadScene(rs.opt.scenePath, rs.opt.overrides);
        if (sceneHash(rs.resolved) != file.header.sceneHash)
            throw CheckpointError(file.path + ": written for another scene: " + rs.opt.scenePath +
                                  " (with the recorded --set overrides) does not resolve to the scene the checkpoint was "
                                  "written with (it or a file it names changed, or it is another scene)");
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitBadInput;
    }
    rs.threads = opt.threads > 0 ? opt.threads : file.header.threads;
    if (rs.threads != file.header.threads && !opt.quiet)
        std::fprintf(stderr, "swirl: note: the checkpoint was written with %d threads, resuming with %d: the result is "
                     "not guaranteed bit-identical to an uninterrupted run\n", file.header.threads, rs.threads);
    tbb::global_control threadLimit(tbb::global_control::max_allowed_parallelism, std::size_t(rs.threads));
    try {
        rs.scene = buildScene(rs.resolved, rs.opt.scenePath);
        restoreSimulation(file, *rs.scene.simulation);
        rs.outDir = std::filesystem::path(file.path).parent_path().string();
        if (rs.outDir.empty()) rs.outDir = ".";
        rs.exporters = std::make_unique<FrameOutputs>(rs.scene.outputs, *rs.scene.simulation, rs.scene.name, rs.opt.scenePath);
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitBadInput;
    }
    return executeRun(rs, &file);
}

namespace {

int executeRun(RunSession& rs, const CheckpointFile* resume) {
    const RunOptions& opt = rs.opt;
    BuiltScene& scene = rs.scene;
    std::unique_ptr<FrameOutputs>& exporters = rs.exporters;
    const std::string& outDir = rs.outDir;
    const int threads = rs.threads;
    std::vector<PreviewMesh> bodyMeshes;
    Simulation& sim = *scene.simulation;
    const double endTime = rs.endTime;
    const int frames = 1 + int(std::floor(endTime * scene.fps + 1e-9));
    if (!opt.quiet) {
        std::fprintf(stderr, "swirl: %s: %zu fluid particles, %zu boundary particles, %dD, r = %g m, %d threads\n",
                     scene.name.c_str(), sim.fluid().size(), sim.boundary().size(), sim.dimension(),
                     sim.settings().particleRadius, threads);
        if (scene.removedOutsideTanks)
            std::fprintf(stderr, "swirl: removed %zu fluid particles outside the tanks (fluid.blocks reach beyond the boundaries they are in)\n",
                         scene.removedOutsideTanks);
        if (scene.removedInsideWalls)
            std::fprintf(stderr, "swirl: removed %zu fluid particles that started inside walls or obstacles\n",
                         scene.removedInsideWalls);
        if (scene.removedInsideBodies)
            std::fprintf(stderr, "swirl: removed %zu fluid particles that started inside rigid bodies\n",
                         scene.removedInsideBodies);
        printRunEstimate(sim, scene.rigid, endTime);
    }

    const StageTimer::Id writeStage = sim.timer().add("write particles");
    std::unique_ptr<BodyWriter> bodyWriter;
    StageTimer::Id bodyStage{};
    if (scene.writeBodies && scene.rigid) {
        bodyWriter = std::make_unique<BodyWriter>(outDir, scene.writeBodyMeshes);
        bodyStage = sim.timer().add("write bodies");
    }
    std::unique_ptr<EnergyWriter> energyWriter;
    StageTimer::Id energyStage{};
    if (scene.writeEnergy) {
        energyWriter = std::make_unique<EnergyWriter>(outDir, scene.energy, sim);
        energyStage = sim.timer().add("write energy");
    }
    RunStatistics stats;
    Progress progress(opt.quiet);
    const auto t0 = std::chrono::steady_clock::now();
    double wallBefore = 0;  // wall time of the run before its checkpoint, s
    auto wall = [&] { return wallBefore + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    int frame = 0;
    int exitCode = kExitSuccess;
    bool nan = false;
    // Run-time guards (fluid/step_guard.h): a leak is an error only where the fluid has no way out.
    StepGuardSettings guardSettings;
    guardSettings.closedDomain = scene.closedDomain;
    guardSettings.maxSpeed = blowUpSpeed(sceneSpeedScale(sim, scene.rigid));
    StepGuard guard(guardSettings);
    GuardViolation violation;
    if (resume) {
        const RunProgress& p = resume->progress;
        frame = p.frame;
        stats = p.stats;
        try {
            guard.restoreState(p.guard);
        } catch (const std::invalid_argument& e) {
            std::cerr << "error: " << resume->path << ": " << e.what() << "\n";
            return kExitBadInput;
        }
        wallBefore = p.wallSeconds;
        sim.timer().restore(p.timers);
        if (bodyWriter) bodyWriter->csv() = p.bodiesCsv;
        if (energyWriter) energyWriter->resume(frame);
        exporters->thumbnails() = p.thumbnails;
        if (!opt.quiet)
            std::fprintf(stderr, "swirl: resuming from %s: step %ld, t = %.6g s, %d frames written\n", resume->path.c_str(),
                         sim.stepCount(), sim.time(), frame);
    }
    const std::uint64_t hash = sceneHash(rs.resolved);
    StageTimer::Id checkpointStage{};
    bool checkpointTimed = false;
    double checkpointSeconds = 0;
    std::size_t checkpointBytes = 0;
    int checkpoints = 0;
    // Writes a checkpoint of the state after the last step (and its frame, if one was due); returns its path.
    auto writeCheckpoint = [&] {
        if (!checkpointTimed) checkpointStage = sim.timer().add("write checkpoint"), checkpointTimed = true;
        std::string path;
        const auto c0 = std::chrono::steady_clock::now();
        sim.timer().time(checkpointStage, [&] {
            RunProgress p;
            p.run = rs.record;
            p.frame = frame;
            p.stats = stats;
            p.guard = guard.saveState();
            p.wallSeconds = wall();
            p.timers = sim.timer().stages();
            if (bodyWriter) p.bodiesCsv = bodyWriter->csv();
            p.thumbnails = exporters->thumbnails();
            CheckpointHeader h;
            h.sceneHash = hash;
            h.threads = threads;
            const std::string bytes = encodeCheckpoint(h, p, sim);
            checkpointBytes = bytes.size();
            path = writeCheckpointFile(outDir, sim.stepCount(), bytes);
        });
        checkpointSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
        ++checkpoints;
        return path;
    };
    auto writeFrame = [&] {
        ++frame;
        if (scene.writeParticles) sim.timer().time(writeStage, [&] { writeParticleFrame(sim, outDir, frame); });
        if (bodyWriter) sim.timer().time(bodyStage, [&] { bodyWriter->writeFrame(*scene.rigid, frame, sim.time()); });
        if (energyWriter) sim.timer().time(energyStage, [&] { energyWriter->writeFrame(sim, frame); });
        if (scene.rigid && exporters->any()) {
            // The previews draw the bodies where they are now.
            bodyMeshes.clear();
            for (std::size_t k = 0; k < scene.rigid->states().size(); ++k) {
                const TriangleMesh m = scene.rigid->worldMesh(k);
                PreviewMesh pm;
                pm.colour = Vec3d(0.85, 0.45, 0.2);
                for (const auto& t : m.triangles) pm.triangles.push_back({m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]});
                bodyMeshes.push_back(std::move(pm));
            }
        }
        exporters->writeFrame(sim, outDir, frame, bodyMeshes);  // times itself ("export vdb", "export preview")
    };
    StopSignals stopSignals;
    int stopSignal = 0;
    std::string checkpointPath;
    try {
        if (!resume) writeFrame();  // frame 1 is the initial state at t = 0
        while (sim.time() < endTime - 1e-9) {
            // Steps land exactly on frame times; the run may end between two frames (--end-time).
            const double frameTime = frame / scene.fps;
            const double target = std::min(frameTime, endTime);
            if (sim.time() < target - 1e-9) {
                sim.step(target);
                const StepReport& r = sim.lastStep();
                stats.add(r);
                if (energyWriter) energyWriter->afterStep(sim);
                violation = guard.check(sim);
                if (violation) {
                    nan = violation.kind == GuardKind::NonFinite;
                    throw std::runtime_error(describeViolation(violation, sim));
                }
                if (guard.firstLeftThisStep() && !opt.quiet) {
                    const Vec3d p = sim.fluid().get<Vec3>("x")[guard.firstLeaver()].cast<double>();
                    std::fprintf(stderr, "%sswirl: note: step %ld, t = %.6g s: fluid particle %zu left the open domain at "
                                 "(%.4g, %.4g, %.4g) m; outflow is counted, not an error\n",
                                 isatty(STDERR_FILENO) ? "\n" : "",  // below the progress line
                                 sim.stepCount(), sim.time(), guard.firstLeaver(), p[0], p[1], p[2]);
                }
                if (!std::isfinite(r.densityErrorPercent) || !std::isfinite(r.divergenceErrorPercent) ||
                    !std::isfinite(r.maxSpeed)) {
                    nan = true;
                    throw std::runtime_error("the simulation produced NaN or Inf at step " +
                                             std::to_string(sim.stepCount()) + ", t = " + std::to_string(sim.time()) +
                                             " s; try a smaller simulation.time_step.max or cfl");
                }
            }
            if (sim.time() >= frameTime - 1e-9) writeFrame();
            progress.update(sim, endTime, frame, frames, wall(), false);
            // Between steps, after the frame a step completed: the state a checkpoint can resume exactly.
            if (g_stopSignal) {
                stopSignal = g_stopSignal;
                break;
            }
            if (rs.checkpointEvery > 0 && sim.stepCount() % rs.checkpointEvery == 0 && sim.time() < endTime - 1e-9)
                checkpointPath = writeCheckpoint();
        }
        if (stopSignal) {
            progress.finish();
            checkpointPath = writeCheckpoint();
            exitCode = stopSignal == SIGINT ? kExitInterrupted : kExitTerminated;
            std::fprintf(stderr,
                         "swirl: %s at step %ld, t = %.6g s: wrote checkpoint %s (%.1f MB in %.2f s); the %d frames written "
                         "so far are kept in %s\n       continue with: swirl resume %s\n",
                         stopSignal == SIGINT ? "interrupted (SIGINT)" : "terminated (SIGTERM)", sim.stepCount(), sim.time(),
                         checkpointPath.c_str(), checkpointBytes / 1e6, checkpointSeconds, frame, outDir.c_str(), outDir.c_str());
        } else {
            progress.update(sim, endTime, frame, frames, wall(), true);
            exporters->finish(outDir);
        }
    } catch (const std::exception& e) {
        progress.finish();
        std::cerr << "error: " << e.what() << "\n";
        if (violation) writeDiagnostic(sim, violation, outDir);
        if (frame > 0 && (scene.writeParticles || scene.writeBodies || exporters->any()))
            std::cerr << "swirl: the " << frame - ((nan || violation) ? 0 : 1) << " frames written so far are kept in " << outDir << "\n";
        if (!checkpointPath.empty())
            std::cerr << "swirl: the last checkpoint is " << checkpointPath << " (swirl resume " << outDir << ")\n";
        exitCode = nan ? kExitNonFinite : violation ? kExitGuardStop : kExitWriteFailed;
    }
    progress.finish();
    const double wallSeconds = wall();
    const Diagnostics d = sim.diagnostics();
    Json summary = makeSummary(scene, stats, d, wallSeconds, frame, threads, nan || d.nonFinite > 0);
    summary["particles_outside_domain_max"] = guard.outsideMax();
    summary["max_compression_percent"] = guard.maxCompressionPercent();
    summary["guard_stop"] = violation ? Json{{"kind", guardKindName(violation.kind)}, {"step", violation.step},
                                             {"time", violation.time}, {"particle", violation.particle},
                                             {"quantity", violation.quantity}}
                                      : Json();
    if (stopSignal) {
        summary["stopped_by_signal"] = stopSignal == SIGINT ? "SIGINT" : "SIGTERM";
        summary["checkpoint"] = checkpointPath;
    }
    if (!opt.summaryPath.empty()) {
        try {
            writeFileAtomically(opt.summaryPath, summary.dump(2) + "\n");
        } catch (const std::exception& e) {
            std::cerr << "error: " << e.what() << "\n";
            if (!exitCode) exitCode = kExitWriteFailed;
        }
    }
    if (!opt.quiet) {
        std::fprintf(stderr,
                     "swirl: %ld steps, %.3f s simulated in %.1f s (%.1f ms/step, %.2f us per particle-step)\n"
                     "       pressure iterations avg %.1f max %d, divergence avg %.1f max %d, "
                     "density error avg %.4f%% max %.4f%%\n"
                     "       peak memory %.1f MB; %d frames in %s\n",
                     stats.steps, sim.time(), wallSeconds, summary["ms_per_step"].get<double>(),
                     summary["us_per_particle_step"].get<double>(), summary["pressure_iterations"]["avg"].get<double>(),
                     stats.pressureIterationsMax, summary["divergence_iterations"]["avg"].get<double>(),
                     stats.divergenceIterationsMax, summary["density_error_percent"]["avg"].get<double>(),
                     stats.densityErrorMax, peakMemoryBytes() / 1e6, frame,
                     (scene.writeParticles || scene.writeBodies || exporters->any()) ? outDir.c_str() : "(no outputs requested)");
        for (auto& stage : sim.timer().stages())
            if (stage.name.rfind("export ", 0) == 0 && stage.calls)
                std::fprintf(stderr, "       %s: %.2f s (%.0f ms per call)\n", stage.name.c_str(), stage.seconds,
                             1000 * stage.seconds / stage.calls);
        if (checkpoints && !stopSignal)
            std::fprintf(stderr, "       %d checkpoints (%.1f MB, last written in %.2f s), the last: %s\n", checkpoints,
                         checkpointBytes / 1e6, checkpointSeconds, checkpointPath.c_str());
        if (stats.pressureCappedSteps)
            std::fprintf(stderr, "       %ld steps hit the pressure iteration cap (simulation.pressure.max_iterations)\n",
                         stats.pressureCappedSteps);
        if (stats.cgFallbackSteps)
            std::fprintf(stderr, "       %ld steps had a CG pressure solve diverge and finished it with Jacobi "
                                 "(a box full of fluid; simulation.pressure.iteration = \"jacobi\" avoids the retry)\n",
                         stats.cgFallbackSteps);
        if (d.outsideDomain || guard.outsideMax())
            std::fprintf(stderr, "       %zu particles ended outside the domain (at most %zu during the run)\n",
                         d.outsideDomain, guard.outsideMax());
        if (sim.emittedParticles() || sim.removedParticles())
            std::fprintf(stderr, "       %zu particles emitted, %zu removed by sinks\n", sim.emittedParticles(),
                         sim.removedParticles());
    }
    return exitCode;
}

}  // namespace

}  // namespace swirl
