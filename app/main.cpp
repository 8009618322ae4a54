// swirl: fluid–rigid co-simulation, headless. `swirl --help` lists the commands.
#include "app/analysis/cavity_sampling.h"
#include "app/analysis/study.h"
#include "app/exit_codes.h"
#include "app/output/frame_memory.h"
#include "app/output/frame_outputs.h"
#include "app/run/runner.h"
#ifdef SWIRL_WITH_MPI
#include "app/run/distributed_run.h"
#endif
#include "app/scene/scene.h"
#include "coupling/mesh.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <memory>

using namespace swirl;

namespace {

// The rank count and this process's rank as an MPI launcher (OpenMPI, MPICH's Hydra, MVAPICH) announces them
// in the environment; {1, 0} when started without one.
std::pair<int, int> launchedRanks() {
    for (const auto& [size, rank] : {std::pair{"OMPI_COMM_WORLD_SIZE", "OMPI_COMM_WORLD_RANK"}, std::pair{"PMI_SIZE", "PMI_RANK"},
                                     std::pair{"MV2_COMM_WORLD_SIZE", "MV2_COMM_WORLD_RANK"}})
        if (const char* n = std::getenv(size)) {
            const char* r = std::getenv(rank);
            return {std::max(1, std::atoi(n)), r ? std::atoi(r) : 0};
        }
    return {1, 0};
}

int checkScene(const std::string& path, const std::vector<std::string>& overrides) {
    try {
        const Json resolved = loadScene(path, overrides);
        const BuiltScene built = buildScene(resolved, path);
        // What `swirl run` checks before its first step: the outputs' requests, and the render plugin where VDB
        // files or previews are asked for, so that a render farm's check fails where its runs would.
        const FrameOutputs exporters(built.outputs, *built.simulation, built.name, path, built.tanks);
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
        if (exporters.any()) std::cerr << "; VDB and preview outputs by " << loadedRenderPlugin();
        std::cerr << "\n";
        return kExitSuccess;
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitBadInput;
    }
}

// A subcommand: what CLI11 parsed it into, and what it does (returns the exit code, app/exit_codes.h).
struct Command {
    CLI::App* cli;
    std::function<int()> execute;
};

Command addRun(CLI::App& app) {
    auto run = std::make_shared<RunOptions>();
    CLI::App* c = app.add_subcommand("run", "run a scene headless, writing per-frame outputs");
    c->add_option("scene", run->scenePath, "scene file (JSON)")->required();
    c->add_option("--out", run->outDir, "output directory (default: out/<scene name>)");
    c->add_option("--set", run->overrides, "override a scene value: path=value (repeatable)");
    c->add_option("--end-time", run->endTime, "stop at this simulated time, s");
    c->add_option("--threads", run->threads, "worker threads (default: all cores)")->check(CLI::PositiveNumber);
    c->add_option("--summary", run->summaryPath, "write a JSON summary of the run here");
    c->add_flag("--quiet", run->quiet, "print errors only");
    c->add_option("--checkpoint-every", run->checkpointEvery,
                  "write a checkpoint every N steps into the output directory, keeping the last two (default: the "
                  "scene's outputs.checkpoint_every; SIGINT/SIGTERM always write one)")
        ->check(CLI::NonNegativeNumber);
    return {c, [run] {
#ifdef SWIRL_WITH_MPI
                if (launchedRanks().first > 1) return runDistributedScene(*run);
#endif
                return runScene(*run);
            }};
}

Command addResume(CLI::App& app) {
    auto resume = std::make_shared<ResumeOptions>();
    CLI::App* c = app.add_subcommand(
        "resume", "continue an interrupted run from its checkpoint to its end time, appending to its outputs");
    c->add_option("checkpoint", resume->path, "the run's output directory (its newest checkpoint) or a checkpoint file")
        ->required();
    c->add_option("--scene", resume->scenePath, "the scene file, if it moved since the run started");
    c->add_option("--threads", resume->threads,
                  "worker threads (default: the checkpoint's; another count is not bit-identical)")
        ->check(CLI::PositiveNumber);
    c->add_flag("--quiet", resume->quiet, "print errors only");
    return {c, [resume] {
#ifdef SWIRL_WITH_MPI
                if (launchedRanks().first > 1) return resumeDistributedRun(*resume);
#endif
                return resumeRun(*resume);
            }};
}

Command addCheck(CLI::App& app) {
    struct Options {
        std::string path;
        std::vector<std::string> overrides;
    };
    auto o = std::make_shared<Options>();
    CLI::App* c = app.add_subcommand("check", "validate a scene and print it with every default filled in");
    c->add_option("scene", o->path, "scene file (JSON)")->required();
    c->add_option("--set", o->overrides, "override a scene value: path=value (repeatable)");
    return {c, [o] { return checkScene(o->path, o->overrides); }};
}

Command addSample(CLI::App& app) {
    auto sample = std::make_shared<CavitySampleOptions>();
    CLI::App* c = app.add_subcommand("sample", "centre-line profiles of a lid-driven cavity frame (CSV), and errors against Ghia et al. 1982");
    c->add_option("scene", sample->scene, "the scene the frame came from (cavity box, particle radius)")->required();
    c->add_option("frame", sample->frame, "a particles.NNNN.ply file")->required();
    c->add_option("--out", sample->outDir, "output directory (default: .)");
    c->add_option("--reynolds", sample->reynolds, "compare with Ghia et al. at this Re (100, 400 or 1000)");
    c->add_option("--lid-speed", sample->lidSpeed, "lid speed, m/s (default 1)");
    c->add_option("--reference", sample->referenceDir, "folder with the Ghia tables (default: assets/reference)");
    c->add_option("--set", sample->overrides,
                  "the overrides the frame was run with, e.g. simulation.particle_radius=0.01 (the kernel "
                  "must match the frame's particles)");
    c->add_option("--vortex-threshold", sample->vortexThreshold,
                  "weakest vortex reported, as a share of the strongest |psi| (default 0.002)");
    c->add_option("--grid", sample->grid, "cells per side of the resampled field (default 128)")->check(CLI::Range(8, 2048));
    c->add_option("--max-u-l2", sample->maxUL2,
                  "with --reynolds: fail (exit 6) when the L2 error of u along x = 0.5 exceeds this (lid speeds)")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--max-u-error", sample->maxUMax, "with --reynolds: fail (exit 6) when the largest error of u exceeds this")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--max-v-l2", sample->maxVL2,
                  "with --reynolds: fail (exit 6) when the L2 error of v along y = 0.5 exceeds this (lid speeds)")
        ->check(CLI::NonNegativeNumber);
    c->add_option("--max-v-error", sample->maxVMax, "with --reynolds: fail (exit 6) when the largest error of v exceeds this")
        ->check(CLI::NonNegativeNumber);
    return {c, [sample] { return sampleCavity(*sample); }};
}

int writePropeller(const PropellerSettings& prop, const std::string& out) {
    try {
        char comment[256];
        std::snprintf(comment, sizeof comment,
                      "swirl propeller: %d blades, diameter %g m, pitch %g m, hub r %g m length %g m, chord %g m, thickness %g m",
                      prop.blades, prop.diameter, prop.pitch, prop.hubRadius, prop.hubLength, prop.chord, prop.thickness);
        writeObj(makePropellerMesh(prop), out, comment);
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitWriteFailed;
    }
    return kExitSuccess;
}

Command addPropeller(CLI::App& app) {
    struct Options {
        PropellerSettings prop;
        std::string out;
    };
    auto o = std::make_shared<Options>();
    PropellerSettings& prop = o->prop;
    CLI::App* c = app.add_subcommand("propeller", "write a generated propeller mesh (closed OBJ, hub along y)");
    c->add_option("out", o->out, "OBJ file to write")->required();
    c->add_option("--blades", prop.blades, "number of blades")->check(CLI::Range(1, 16));
    c->add_option("--diameter", prop.diameter, "tip diameter, m")->check(CLI::PositiveNumber);
    c->add_option("--pitch", prop.pitch, "advance per turn, m (right-handed about +y)");
    c->add_option("--hub-radius", prop.hubRadius, "m")->check(CLI::PositiveNumber);
    c->add_option("--hub-length", prop.hubLength, "m")->check(CLI::PositiveNumber);
    c->add_option("--chord", prop.chord, "blade width, m")->check(CLI::PositiveNumber);
    c->add_option("--thickness", prop.thickness, "blade thickness, m")->check(CLI::PositiveNumber);
    return {c, [o] { return writePropeller(o->prop, o->out); }};
}

// `swirl study accuracy`; the group `study` only holds it.
Command addStudy(CLI::App& app) {
    struct Options {
        StudyOptions study;
        bool noPlot = false;
    };
    auto o = std::make_shared<Options>();
    StudyOptions& study = o->study;
    CLI::App* group = app.add_subcommand("study", "studies the tool runs on its own scenes");
    group->require_subcommand(1);
    CLI::App* c = group->add_subcommand(
        "accuracy", "what accuracy costs in time: sweeps of tolerances, radius, CFL, micropolar and XSPH against "
                    "reference solutions (CSV, Markdown, gnuplot plots)");
    c->add_option("--out", study.outDir, "output directory (default: docs/accuracy)");
    c->add_flag("--quick", study.quick, "two points per knob at tiny sizes (under a minute; not for reading)");
    c->add_option("--threads", study.threads, "worker threads (default: all cores)")->check(CLI::PositiveNumber);
    c->add_option("--source", study.sourceDir, "folder holding assets/scenes and assets/reference (default: .)");
    c->add_flag("--no-plot", o->noPlot, "do not run gnuplot (the script and its data are still written)");
    return {c, [o] {
                StudyOptions s = o->study;
                s.plot = !o->noPlot;
                s.command = "swirl study accuracy --out " + s.outDir + (s.quick ? " --quick" : "") +
                            (s.threads > 0 ? " --threads " + std::to_string(s.threads) : "");
                return runAccuracyStudy(s);
            }};
}

Command addParams(CLI::App& app) {
    auto markdown = std::make_shared<bool>(false);
    CLI::App* c = app.add_subcommand("params", "list every scene parameter with unit, default and range");
    c->add_flag("--markdown", *markdown, "as a Markdown table");
    return {c, [markdown] {
                std::cout << formatParameters(*markdown);
                return kExitSuccess;
            }};
}

}  // namespace

int main(int argc, char** argv) {
    swirl::reuseLargeAllocationsAcrossFrames();
    CLI::App app{"swirl: micropolar SPH fluid simulation with rigid-body coupling"};
    app.require_subcommand(1);
    const std::vector<Command> commands = {addRun(app),       addResume(app), addCheck(app), addSample(app),
                                           addPropeller(app), addStudy(app),  addParams(app)};
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    // N copies of one command would each do the whole work and overwrite each other's files: only `run` is
    // distributed (in a build with MPI); every other command refuses before anything is read or written, with
    // one message (rank 0's).
    if (const auto [ranks, rank] = launchedRanks(); ranks > 1) {
#ifdef SWIRL_WITH_MPI
        if (*commands[0].cli) return commands[0].execute();  // run
        if (*commands[1].cli) return commands[1].execute();  // resume
        const char* what = "only `swirl run` and `swirl resume` run on several ranks (docs/scale-out.md)";
#else
        const char* what = "this build has no MPI (install libopenmpi-dev and rebuild, docs/building.md)";
#endif
        if (rank == 0)
            std::cerr << "error: started as " << ranks << " MPI ranks; " << what << ": run without mpirun or with -np 1\n";
        return kExitSeveralRanks;
    }
    for (const Command& c : commands)
        if (*c.cli) return c.execute();
    return kExitUsage;
}
