// `swirl sample --reynolds N --max-*`: the cavity validation's pass/fail. A frame of the cavity at rest (u = v = 0
// everywhere) is as far from Ghia's profiles as the profiles are from zero, so its errors are known: the RMS and
// the largest magnitude of Ghia's tabulated u and v at Re = 100.
#include "app/exit_codes.h"
#include "app/output/ply_writer.h"
#include "cli_process.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

using namespace swirl;
namespace fs = std::filesystem;

namespace {

struct SampleCase {
    fs::path dir, frame;
    std::string scene;
};

// The shipped cavity at r = 2 cm, written at t = 0 (at rest) by the run's PLY writer.
SampleCase restingCavityFrame(const std::string& name) {
    SampleCase c;
    c.dir = test::scratchPath("sample_cli_" + name);
    fs::remove_all(c.dir);
    fs::create_directories(c.dir);
    c.scene = test::sourcePath("assets/scenes/cavity_2d.json");
    BuiltScene built = test::buildShipped("assets/scenes/cavity_2d.json", {"simulation.particle_radius=0.02"});
    c.frame = writeParticleFrame(*built.simulation, c.dir.string(), 1);
    return c;
}

test::ProcessResult sample(const SampleCase& c, std::vector<std::string> extra) {
    std::vector<std::string> args = {"sample", c.scene, c.frame.string(), "--set", "simulation.particle_radius=0.02",
                                     "--reference", test::sourcePath("assets/reference"), "--out", (c.dir / "out").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return test::runSwirl(args, c.dir / "log.txt");
}

}  // namespace

// A fluid at rest has Ghia's profiles as its errors: u on x = 0.5 L2 0.412, max 0.841 (the lid's point is not
// sampled), v on y = 0.5 L2 0.142, max 0.245 (measured; the RMS and largest |u|, |v| of Tables I and II) — above
// every accuracy limit the validation uses and below 2.
TEST(SampleLimits, AnErrorAboveItsLimitExitsSixNamingTheErrorAndTheLimit) {
    const SampleCase c = restingCavityFrame("exceeded");
    const test::ProcessResult r = sample(c, {"--reynolds", "100", "--max-u-l2", "0.05", "--max-v-l2", "2"});
    EXPECT_EQ(r.exitCode, kExitValidationFailed) << r.output;
    EXPECT_NE(r.output.find("u(x = 0.5) L2 error"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("exceeds --max-u-l2 0.0500"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("--max-v-l2 2"), std::string::npos) << "v is within its limit:\n" << r.output;
    // The errors are still printed and written, and the file says which limit failed.
    EXPECT_NE(r.output.find("Ghia Re = 100: u(x = 0.5) L2"), std::string::npos) << r.output;
    std::ifstream in(c.dir / "out" / "ghia_errors.json");
    const Json e = Json::parse(in);
    EXPECT_EQ(e["exceeded"], Json::array({"max-u-l2"}));
    EXPECT_DOUBLE_EQ(e["limits"]["max-u-l2"].get<double>(), 0.05);
    const double ul2 = e["u_vertical_centreline"]["l2"].get<double>();
    EXPECT_NEAR(ul2, 0.412, 0.001);  // RMS of Ghia's 17 u values with u = 0 sampled (the frame is at rest)
    fs::remove_all(c.dir);
}

TEST(SampleLimits, ErrorsWithinEveryLimitExitZero) {
    const SampleCase c = restingCavityFrame("within");
    const test::ProcessResult r =
        sample(c, {"--reynolds", "100", "--max-u-l2", "2", "--max-u-error", "2", "--max-v-l2", "2", "--max-v-error", "2"});
    EXPECT_EQ(r.exitCode, kExitSuccess) << r.output;
    EXPECT_NE(r.output.find("every error within its limit"), std::string::npos) << r.output;
    fs::remove_all(c.dir);
}

TEST(SampleLimits, MaxErrorLimitsAreCheckedApartFromTheL2Ones) {
    const SampleCase c = restingCavityFrame("max");
    const test::ProcessResult r = sample(c, {"--reynolds", "100", "--max-u-l2", "2", "--max-v-error", "0.1"});
    EXPECT_EQ(r.exitCode, kExitValidationFailed) << r.output;
    EXPECT_NE(r.output.find("v(y = 0.5) max error"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("exceeds --max-u-l2"), std::string::npos) << r.output;
    fs::remove_all(c.dir);
}

TEST(SampleLimits, ALimitWithoutAReynoldsNumberIsAUsageErrorBeforeAnythingIsWritten) {
    const SampleCase c = restingCavityFrame("no_reynolds");
    const test::ProcessResult r = sample(c, {"--max-u-l2", "0.05"});
    EXPECT_EQ(r.exitCode, kExitBadInput) << r.output;
    EXPECT_NE(r.output.find("need --reynolds"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(c.dir / "out" / "centreline_u.csv"));
    fs::remove_all(c.dir);
}
