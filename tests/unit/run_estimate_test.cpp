// The pre-run memory estimate (app/run/run_limits.h) against the peak resident memory the run then reaches, as a
// user sees them: `swirl run --summary`, estimate.memory_bytes against peak_memory_bytes. Issue 17 asks for 25 %
// at 10k, 1M and 12M particles; the 1M and 12M runs are too long for the default suite and are recorded in
// docs/scenes.md (paper scale). At 10k the process's fixed ~42 MB dominates both figures, so the 125k micropolar
// bench is here too: there the lists and fields still to come are 46 % of the peak.
#include "cli_process.h"
#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace swirl;

namespace {

struct EstimateCase {
    const char* name;
    const char* scene;
    std::vector<std::string> sets;
    const char* endTime;
};

std::ostream& operator<<(std::ostream& os, const EstimateCase& c) { return os << c.name; }

class RunEstimate : public ::testing::TestWithParam<EstimateCase> {};

TEST_P(RunEstimate, MemoryIsWithinAQuarterOfThePeakTheRunReaches) {
    const EstimateCase& c = GetParam();
    const test::ScratchDir work(std::string("run_estimate_") + c.name);
    std::vector<std::string> args = {"run", test::sourcePath(c.scene), "--end-time", c.endTime, "--set", "outputs={}",
                                     "--quiet", "--out", (work / "out").string(), "--summary", (work / "s.json").string()};
    for (const std::string& s : c.sets) args.insert(args.end(), {"--set", s});
    const test::ProcessResult run = test::runSwirl(args, work / "log.txt");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    const nlohmann::json s = nlohmann::json::parse(test::readFile(work / "s.json"));
    const double estimate = s["estimate"]["memory_bytes"], peak = s["peak_memory_bytes"];
    ASSERT_GT(peak, 0) << "no VmHWM in /proc/self/status";
    EXPECT_NEAR(estimate / peak, 1.0, 0.25) << c.name << ": " << s["fluid_particles"] << " particles, estimated "
                                            << estimate / 1e6 << " MB, peak " << peak / 1e6 << " MB";
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, RunEstimate,
    ::testing::Values(
        EstimateCase{"dam_break_3d_10k", "assets/scenes/dam_break_3d.json", {"simulation.particle_radius=0.012"}, "0.03"},
        EstimateCase{"dam_break_2d_10k", "assets/scenes/dam_break_2d.json", {"simulation.particle_radius=0.001"}, "0.01"},
        EstimateCase{"sphere_obstacle_9k_micropolar_bodies", "assets/scenes/sphere_obstacle.json",
                     {"simulation.particle_radius=0.0152"}, "0.03"},
        EstimateCase{"river_emitter_sink", "assets/scenes/river.json", {}, "0.1"},
        EstimateCase{"bench_125k_micropolar", "assets/scenes/bench/dam_break_118k_micropolar.json", {}, "0.01"}),
    [](const ::testing::TestParamInfo<EstimateCase>& info) { return std::string(info.param.name); });

}  // namespace
