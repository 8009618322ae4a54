// swirl: fluid–rigid co-simulation, headless. `swirl --help` lists the commands.
#include "app/cavity_field.h"
#include "app/file_util.h"
#include "app/ply_writer.h"
#include "app/runner.h"
#include "app/sampling.h"
#include "app/scene.h"
#include "app/study.h"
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
        if (built.removedFluidParticles) std::cerr << " (" << built.removedFluidParticles << " removed from walls)";
        std::cerr << "\n";
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return 2;
    }
}

struct SampleOptions {
    std::string scene, frame, outDir = ".", referenceDir = "assets/reference";
    int reynolds = 0;
    int grid = 128;
    double vortexThreshold = 2e-3;
    std::vector<std::string> overrides;  // the --set values the frame was run with (particle radius, ...)
    double lidSpeed = 1.0;
};

// Centre-line profiles of a lid-driven cavity frame (the scene's first boundary box), as CSV, and their
// errors against Ghia et al. (1982) when a Reynolds number is given.
int sampleCavity(const SampleOptions& o) {
    try {
        const Json scene = loadScene(o.scene, o.overrides);
        if (scene["boundaries"].empty()) throw SceneError(o.scene + ": boundaries: sample needs the cavity's box");
        const Json& box = scene["boundaries"][0];
        const Vec3d lo(box["min"][0].get<double>(), box["min"][1].get<double>(), 0);
        const double size = box["max"][0].get<double>() - lo[0];
        if (std::abs(box["max"][1].get<double>() - lo[1] - size) > 1e-9 * size)
            throw SceneError(o.scene + ": boundaries[0]: sample expects a square cavity");
        const double r = scene["simulation"]["particle_radius"].get<double>();
        const CubicSplineKernel kernel(Real(4 * r), scene["simulation"]["dimension"].get<int>());
        const ParticleData data = readParticlesPly(o.frame);
        ensureWritableDirectory(o.outDir);

        ReferenceProfile uLine, vLine;
        for (int k = 0; k <= 128; ++k) {
            uLine.position.push_back(k / 128.0);
            vLine.position.push_back(k / 128.0);
        }
        uLine.value.assign(129, 0.0);
        vLine.value.assign(129, 0.0);
        const ProfileError u = compareCentreline(data, kernel, uLine, true, lo, size, o.lidSpeed);
        const ProfileError v = compareCentreline(data, kernel, vLine, false, lo, size, o.lidSpeed);
        std::string uCsv = "y,u\n", vCsv = "x,v\n";
        for (int k = 0; k <= 128; ++k) {
            uCsv += std::to_string(uLine.position[k]) + "," + std::to_string(u.sampled[k]) + "\n";
            vCsv += std::to_string(vLine.position[k]) + "," + std::to_string(v.sampled[k]) + "\n";
        }
        writeFileAtomically(o.outDir + "/centreline_u.csv", uCsv);
        writeFileAtomically(o.outDir + "/centreline_v.csv", vCsv);
        std::cout << "wrote " << o.outDir << "/centreline_u.csv and centreline_v.csv (unit cavity coordinates, "
                  << "velocities over the lid speed)\n";

        // The whole field: grid CSV, picture, vortex centres.
        const CavityField field = sampleCavityField(data, kernel, lo, size, o.lidSpeed, o.grid);
        std::string fieldCsv = "x,y,u,v,psi\n";
        for (int j = 0; j < field.n; ++j)
            for (int i = 0; i < field.n; ++i) {
                const Vec3d& u = field.velocity[std::size_t(j) * field.n + i];
                char line[160];
                std::snprintf(line, sizeof line, "%.6f,%.6f,%.6g,%.6g,%.6g\n", (i + 0.5) / field.n, (j + 0.5) / field.n,
                              u.x(), u.y(), field.at(field.streamFunction, i, j));
                fieldCsv += line;
            }
        writeFileAtomically(o.outDir + "/field.csv", fieldCsv);
        writeFileAtomically(o.outDir + "/velocity.png", encodePng(renderCavityField(field, 512)));
        Json vortices = Json::array();
        for (const VortexCentre& v : findVortexCentres(field, 0.08, o.vortexThreshold))
            vortices.push_back({{"where", v.where}, {"x", v.x}, {"y", v.y}, {"psi", v.psi},
                                {"sense", v.sense < 0 ? "clockwise" : "counter-clockwise"}});
        Json vj = {{"units", "unit cavity; psi over lid speed times L"}, {"grid", o.grid}, {"vortices", vortices}};
        writeFileAtomically(o.outDir + "/vortices.json", vj.dump(2) + "\n");
        std::printf("%zu vortex centres", vortices.size());
        if (!vortices.empty())
            std::printf("; primary at (%.4f, %.4f), psi %.4f", vortices[0]["x"].get<double>(), vortices[0]["y"].get<double>(),
                        vortices[0]["psi"].get<double>());
        std::printf(" (field.csv, velocity.png, vortices.json)\n");
        if (o.reynolds > 0) {
            const ReferenceProfile gu = readGhiaProfile(o.referenceDir + "/ghia1982_table1_u_vertical_centerline.csv", o.reynolds);
            const ReferenceProfile gv = readGhiaProfile(o.referenceDir + "/ghia1982_table2_v_horizontal_centerline.csv", o.reynolds);
            const ProfileError eu = compareCentreline(data, kernel, gu, true, lo, size, o.lidSpeed);
            const ProfileError ev = compareCentreline(data, kernel, gv, false, lo, size, o.lidSpeed);
            Json errors = {{"reynolds", o.reynolds},
                           {"source", "Ghia, Ghia & Shin, J. Comput. Phys. 48 (1982) 387, Tables I and II"},
                           {"u_vertical_centreline", {{"l2", eu.l2}, {"max", eu.max}}},
                           {"v_horizontal_centreline", {{"l2", ev.l2}, {"max", ev.max}}}};
            writeFileAtomically(o.outDir + "/ghia_errors.json", errors.dump(2) + "\n");
            std::printf("Ghia Re = %d: u(x = 0.5) L2 %.4f max %.4f; v(y = 0.5) L2 %.4f max %.4f\n", o.reynolds, eu.l2,
                        eu.max, ev.l2, ev.max);
        }
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return 2;
    }
}

void listParameters(bool markdown) {
    if (markdown) std::cout << "| parameter | expected | default | description |\n|---|---|---|---|\n";
    for (const ParamSpec& s : sceneParameters()) {
        const bool container = s.type == ParamType::Object || s.type == ParamType::OptionalObject ||
                               s.type == ParamType::ObjectArray;
        std::string def = container ? (s.type == ParamType::OptionalObject ? "(off unless named)" : "")
                                    : (s.defaultValue.is_null() ? "(required)" : s.defaultValue.dump());
        if (markdown)
            std::cout << "| `" << s.path << "` | " << describeExpected(s) << " | " << def << " | " << s.description << " |\n";
        else
            std::printf("%-48s %-34s %-20s %s\n", s.path.c_str(), describeExpected(s).c_str(), def.c_str(),
                        s.description.c_str());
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

    SampleOptions sample;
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
            return 4;
        }
        return 0;
    }
    if (*accuracyCmd) {
        study.plot = !noPlot;
        study.command = "swirl study accuracy --out " + study.outDir + (study.quick ? " --quick" : "") +
                        (study.threads > 0 ? " --threads " + std::to_string(study.threads) : "");
        return runAccuracyStudy(study);
    }
    if (*paramsCmd) {
        listParameters(markdown);
        return 0;
    }
    return 1;
}
