// `swirl run` and `swirl resume`: a RunSession prepared from a scene file or from a checkpoint, handed to the
// run loop (run_loop.cpp); the statistics and summary JSON of a run.
#include "app/run/runner.h"

#include "app/output/file_util.h"
#include "app/output/frame_outputs.h"
#include "app/run/checkpoint.h"
#include "app/run/run_loop.h"
#include "fluid/step_guard.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <filesystem>
#include <iostream>
#include <memory>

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
    limitedCompressionSteps += r.limitedCompressions > 0;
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
    // Effects that join several stages (micropolar: accelerations and before-pressure) appear once, summed.
    for (auto& stage : sim.timer().stages()) phases[stage.name] = phases.value(stage.name, 0.0) + stage.seconds;
    s["phase_seconds"] = phases;
    s["pressure_iterations"] = {{"avg", st.pressureIterationsSum / steps}, {"max", st.pressureIterationsMax}};
    s["divergence_iterations"] = {{"avg", st.divergenceIterationsSum / steps}, {"max", st.divergenceIterationsMax}};
    s["density_error_percent"] = {{"avg", st.densityErrorSum / steps}, {"max", st.densityErrorMax}};
    s["divergence_error_percent"] = {{"avg", st.divergenceErrorSum / steps}, {"max", st.divergenceErrorMax}};
    s["pressure_capped_steps"] = st.pressureCappedSteps;
    s["divergence_capped_steps"] = st.divergenceCappedSteps;
    s["pressure_cg_fallback_steps"] = st.cgFallbackSteps;
    s["limited_compression_steps"] = st.limitedCompressionSteps;
    s["kinetic_energy"] = d.kineticEnergy;
    s["potential_energy"] = d.potentialEnergy;
    s["linear_momentum"] = {d.linearMomentum[0], d.linearMomentum[1], d.linearMomentum[2]};
    s["max_speed"] = d.maxSpeed;
    s["simulation_memory_bytes"] = sim.memoryBytes();
    const Simulation::MemoryBreakdown mem = sim.memoryBreakdown();
    s["simulation_memory_breakdown_bytes"] = {{"fluid_fields", mem.fluidFields}, {"boundary_fields", mem.boundaryFields},
                                              {"grids", mem.grids}, {"neighbor_lists", mem.neighborLists},
                                              {"other", mem.other}};
    s["neighbor_pairs"] = {{"fluid", sim.fluidNeighbors().totalPairs()}, {"boundary", sim.boundaryNeighbors().totalPairs()}};
    s["peak_memory_bytes"] = peakMemoryBytes();
    s["peak_memory_bytes_per_fluid_particle"] = double(peakMemoryBytes()) / std::max<std::size_t>(1, sim.fluid().size());
    s["nan_detected"] = nanDetected;
    s["particles_outside_domain"] = d.outsideDomain;
    return s;
}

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
        rs.exporters = std::make_unique<FrameOutputs>(rs.scene.outputs, *rs.scene.simulation, rs.scene.name, opt.scenePath, rs.scene.tanks);
        if (rs.scene.writeParticles || rs.scene.writeBodies || rs.scene.writeEnergy || rs.exporters->any() ||
            rs.scene.probes.any() || !opt.summaryPath.empty())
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
    rs.record = encodeRunRecord({opt.scenePath, opt.overrides, rs.endTime, opt.summaryPath, rs.checkpointEvery});
    return runSession(rs, nullptr);
}

int resumeRun(const ResumeOptions& opt) {
    CheckpointFile file;
    RunSession rs;
    try {
        file = readCheckpoint(findCheckpoint(opt.path));
        const RunRecord rec = decodeRunRecord(file, opt.scenePath);
        rs.opt.scenePath = rec.scenePath;
        rs.opt.overrides = rec.overrides;
        rs.opt.summaryPath = rec.summaryPath;
        rs.opt.quiet = opt.quiet;
        rs.endTime = rec.endTime;
        rs.checkpointEvery = rec.checkpointEvery;
        rs.record = encodeRunRecord(rec);
        rs.resolved = loadScene(rs.opt.scenePath, rs.opt.overrides);
        checkSceneMatches(file, rs.resolved, rs.opt.scenePath);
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
        rs.exporters = std::make_unique<FrameOutputs>(rs.scene.outputs, *rs.scene.simulation, rs.scene.name, rs.opt.scenePath, rs.scene.tanks);
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitBadInput;
    }
    return runSession(rs, &file);
}

}  // namespace swirl
