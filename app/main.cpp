// swirl: fluid–rigid co-simulation, headless. `swirl --help` lists the commands.
#include "app/analysis/cavity_sampling.h"
#include "app/exit_codes.h"
#include "app/output/file_util.h"
#include "app/output/ply_writer.h"
#include "app/run/runner.h"
#include "app/analysis/sampling.h"
#include "app/scene/scene.h"
#include "app/analysis/study.h"
#include "coupling/mesh.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

using namespace swirl;

namespace {

int checkScene(const std::string& path, const std::vector<std::string>& overrides) {
    try {
        const Json resolved = loadScene(path, overrides);
        const BuiltScene built = buildScene(resolved, path);
        std::cout << resolved.dump(2) << "\n";
        std::cerr << path << ": ok: " << built.simulation->fluid().size() << " fluid particles, "
                  << built.simulation->boundary().size() << " boundary particles";
        std::string removed;
        const auto note = [&](std::size_t n, const char* where) {
            if (n) removed += (removed.empty() ? "" : ", ") + std::to_string(n) + " removed " + where;
        };
        note(built.removedOutsideTanks, "outside the tanks");
        note(built.removedInsideWalls, "inside walls or obstacles");
        note(built.removedInsideBodies, "inside rigid bodies");
        if (!removed.empty()) std::cerr << " (" << removed << ")";
        std::cerr << "\n";
        return kExitSuccess;
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitBadInput;
    }
}


}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"swirl: micropolar SPH fluid simulation with rigid-body coupling"};
    app.require_subcommand(1);

    RunOptions run;
    CLI::App* runCmd = app.add_subcommand("run", "run a scene headless, writing per-frame outputs");
    runCmd->add_option("scene", run.scenePath, "scene file (JSON)")->required();
    runCmd->add_option("--out", run.outDir, "output directory (default: out/<scene name>)");
    runCmd->add_option("--set", run.overrides, "override a scene value: path=value (repeatable)");
    runCmd->add_option("--end-time", run.endTime, "stop at this simulated time, s");
    runCmd->add_option("--threads", run.threads, "worker threads (default: all cores)")->check(CLI::PositiveNumber);
    runCmd->add_option("--summary", run.summaryPath, "write a JSON summary of the run here");
    runCmd->add_flag("--quiet", run.quiet, "print errors only");
    runCmd->add_option("--checkpoint-every", run.checkpointEvery,
                       "write a checkpoint every N steps into the output directory, keeping the last two (default: the "
                       "scene's outputs.checkpoint_every; SIGINT/SIGTERM always write one)")
        ->check(CLI::NonNegativeNumber);

    ResumeOptions resume;
    CLI::App* resumeCmd = app.add_subcommand(
        "resume", "continue an interrupted run from its checkpoint to its end time, appending to its outputs");
    resumeCmd->add_option("checkpoint", resume.path, "the run's output directory (its newest checkpoint) or a checkpoint file")
        ->required();
    resumeCmd->add_option("--scene", resume.scenePath, "the scene file, if it moved since the run started");
    resumeCmd->add_option("--threads", resume.threads,
                          "worker threads (default: the checkpoint's; another count is not bit-identical)")
        ->check(CLI::PositiveNumber);
    resumeCmd->add_flag("--quiet", resume.quiet, "print errors only");

    std::string checkPath;
    std::vector<std::string> checkOverrides;
    CLI::App* checkCmd = app.add_subcommand("check", "validate a scene and print it with every default filled in");
    checkCmd->add_option("scene", checkPath, "scene file (JSON)")->required();
    checkCmd->add_option("--set", checkOverrides, "override a scene value: path=value (repeatable)");

    CavitySampleOptions sample;
    CLI::App* sampleCmd = app.add_subcommand("sample", "centre-line profiles of a lid-driven cavity frame (CSV), and errors against Ghia et al. 1982");
    sampleCmd->add_option("scene", sample.scene, "the scene the frame came from (cavity box, particle radius)")->required();
    sampleCmd->add_option("frame", sample.frame, "a particles.NNNN.ply file")->required();
    sampleCmd->add_option("--out", sample.outDir, "output directory (default: .)");
    sampleCmd->add_option("--reynolds", sample.reynolds, "compare with Ghia et al. at this Re (100, 400 or 1000)");
    sampleCmd->add_option("--lid-speed", sample.lidSpeed, "lid speed, m/s (default 1)");
    sampleCmd->add_option("--reference", sample.referenceDir, "folder with the Ghia tables (default: assets/reference)");
    sampleCmd->add_option("--set", sample.overrides,
                          "the overrides the frame was run with, e.g. simulation.particle_radius=0.01 (the kernel "
                          "must match the frame's particles)");
    sampleCmd->add_option("--vortex-threshold", sample.vortexThreshold,
                          "weakest vortex reported, as a share of the strongest |psi| (default 0.002)");
    sampleCmd->add_option("--grid", sample.grid, "cells per side of the resampled field (default 128)")->check(CLI::Range(8, 2048));

    PropellerSettings prop;
    std::string propOut;
    CLI::App* meshCmd = app.add_subcommand("propeller", "write a generated propeller mesh (closed OBJ, hub along y)");
    meshCmd->add_option("out", propOut, "OBJ file to write")->required();
    meshCmd->add_option("--blades", prop.blades, "number of blades")->check(CLI::Range(1, 16));
    meshCmd->add_option("--diameter", prop.diameter, "tip diameter, m")->check(CLI::PositiveNumber);
    meshCmd->add_option("--pitch", prop.pitch, "advance per turn, m (right-handed about +y)");
    meshCmd->add_option("--hub-radius", prop.hubRadius, "m")->check(CLI::PositiveNumber);
    meshCmd->add_option("--hub-length", prop.hubLength, "m")->check(CLI::PositiveNumber);
    meshCmd->add_option("--chord", prop.chord, "blade width, m")->check(CLI::PositiveNumber);
    meshCmd->add_option("--thickness", prop.thickness, "blade thickness, m")->check(CLI::PositiveNumber);

    StudyOptions study;
    CLI::App* studyCmd = app.add_subcommand("study", "studies the tool runs on its own scenes");
    studyCmd->require_subcommand(1);
    CLI::App* accuracyCmd = studyCmd->add_subcommand(
        "accuracy", "what accuracy costs in time: sweeps of tolerances, radius, CFL, micropolar and XSPH against "
                    "reference solutions (CSV, Markdown, gnuplot plots)");
    accuracyCmd->add_option("--out", study.outDir, "output directory (default: docs/accuracy)");
    accuracyCmd->add_flag("--quick", study.quick, "two points per knob at tiny sizes (under a minute; not for reading)");
    accuracyCmd->add_option("--threads", study.threads, "worker threads (default: all cores)")->check(CLI::PositiveNumber);
    accuracyCmd->add_option("--source", study.sourceDir, "folder holding assets/scenes and assets/reference (default: .)");
    bool noPlot = false;
    accuracyCmd->add_flag("--no-plot", noPlot, "do not run gnuplot (the script and its data are still written)");

    bool markdown = false;
    CLI::App* paramsCmd = app.add_subcommand("params", "list every scene parameter with unit, default and range");
    paramsCmd->add_flag("--markdown", markdown, "as a Markdown table");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    if (*runCmd) return runScene(run);
    if (*resumeCmd) return resumeRun(resume);
    if (*checkCmd) return checkScene(checkPath, checkOverrides);
    if (*sampleCmd) return sampleCavity(sample);
    if (*meshCmd) {
        try {
            char comment[256];
            std::snprintf(comment, sizeof comment,
                          "swirl propeller: %d blades, diameter %g m, pitch %g m, hub r %g m length %g m, chord %g m, thickness %g m",
                          prop.blades, prop.diameter, prop.pitch, prop.hubRadius, prop.hubLength, prop.chord, prop.thickness);
            writeObj(makePropellerMesh(prop), propOut, comment);
        } catch (const std::exception& e) {
            std::cerr << "error: " << e.what() << "\n";
            return kExitWriteFailed;
        }
        return kExitSuccess;
    }
    if (*accuracyCmd) {
        study.plot = !noPlot;
        study.command = "swirl study accuracy --out " + study.outDir + (study.quick ? " --quick" : "") +
                        (study.threads > 0 ? " --threads " + std::to_string(study.threads) : "");
        return runAccuracyStudy(study);
    }
    if (*paramsCmd) {
        std::cout << formatParameters(markdown);
        return kExitSuccess;
    }
    return kExitUsage;
}
