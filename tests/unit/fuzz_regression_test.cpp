// Replays scene inputs through the front end the fuzz target exercises (tests/fuzz/scene_input.h): the
// inputs the fuzzer found (tests/data/fuzz/), the bad-input suite and every shipped scene. Each must be
// built or rejected with a SceneError; any other exception, or a crash, fails here in the default suite.
#include "scene_input.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <cstdio>
#include <sstream>

using namespace swirl;

namespace {

// Files directly in `dir` (not recursive), sorted so that failures read the same every run.
std::vector<std::filesystem::path> filesIn(const std::string& dir) {
    std::vector<std::filesystem::path> out;
    if (!std::filesystem::is_directory(test::sourcePath(dir))) return out;  // no finding kept yet
    for (const auto& e : std::filesystem::directory_iterator(test::sourcePath(dir)))
        if (e.is_regular_file()) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

// Each file under its own name (relative mesh paths resolve as for a user), without the fuzzing size cap.
std::vector<std::string> replay(const std::string& dir, fuzz::SceneInputResult expected) {
    std::vector<std::string> others;
    for (const auto& p : filesIn(dir)) {
        SCOPED_TRACE(p.string());
        fuzz::SceneInputResult r = expected;
        EXPECT_NO_THROW(r = fuzz::runSceneInput(test::readFile(p), p.string(), false));
        if (r != expected) others.push_back(p.filename().string());
    }
    return others;
}

}  // namespace

TEST(FuzzRegression, FoundInputsAreRejectedWithASceneError) {
    // Every finding so far is a bad scene: it must be rejected with a SceneError, not escape as another exception.
    std::string notRejected;
    for (const std::string& f : replay("tests/fuzz/regressions", fuzz::SceneInputResult::Rejected)) notRejected += f + " ";
    EXPECT_EQ(notRejected, "");
}

TEST(FuzzRegression, BadInputSuiteIsRejectedWithASceneError) {
    // Two build: the VDB exporter rejects an omega grid without micropolar when the run opens its outputs,
    // and valid_small_2d.json is the base of the run-time failures (unwritable directory, disk full).
    std::string built;
    for (const std::string& f : replay("tests/data/bad", fuzz::SceneInputResult::Rejected)) built += f + " ";
    std::printf("bad inputs the front end builds (they fail in the run): %s\n", built.c_str());
    EXPECT_EQ(built, "omega_vdb_without_micropolar.json valid_small_2d.json ");
}

TEST(FuzzRegression, ShippedScenesAreNotRejected) {
    // With the fuzzing size cap (shipped_scenes_test builds and steps them all at full size).
    for (const auto& p : filesIn("assets/scenes")) {
        SCOPED_TRACE(p.string());
        fuzz::SceneInputResult r = fuzz::SceneInputResult::Rejected;
        EXPECT_NO_THROW(r = fuzz::runSceneInput(test::readFile(p), p.string()));
        EXPECT_NE(r, fuzz::SceneInputResult::Rejected);
    }
}
