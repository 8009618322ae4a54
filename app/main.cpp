// swirl: fluid–rigid co-simulation, headless. `swirl --help` lists the commands.
#include "app/runner.h"
#include "app/scene.h"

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

    std::string checkPath;
    std::vector<std::string> checkOverrides;
    CLI::App* checkCmd = app.add_subcommand("check", "validate a scene and print it with every default filled in");
    checkCmd->add_option("scene", checkPath, "scene file (JSON)")->required();
    checkCmd->add_option("--set", checkOverrides, "override a scene value: path=value (repeatable)");

    bool markdown = false;
    CLI::App* paramsCmd = app.add_subcommand("params", "list every scene parameter with unit, default and range");
    paramsCmd->add_flag("--markdown", markdown, "as a Markdown table");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    if (*runCmd) return runScene(run);
    if (*checkCmd) return checkScene(checkPath, checkOverrides);
    if (*paramsCmd) {
        listParameters(markdown);
        return 0;
    }
    return 1;
}
