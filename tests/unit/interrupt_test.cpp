// Clean interruption from the CLI: SIGINT or SIGTERM during `swirl run` finishes the step, writes a
// checkpoint, keeps the frames, says how to resume and exits with 128 + the signal; `swirl resume` then
// finishes the run, and its last frame equals the uninterrupted run's byte for byte.
#include "cli_process.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <csignal>
#include <thread>

namespace fs = std::filesystem;
using namespace swirl;

namespace {

std::vector<std::string> runArgs(const fs::path& out) {
    return {"run", test::sourcePath("assets/scenes/dam_break_2d.json"), "--set", "simulation.particle_radius=0.005",
            "--end-time", "0.6", "--threads", "1", "--quiet", "--out", out.string()};
}

void checkInterruptAndResume(int signal, int expectedExit, const std::string& name) {
    const fs::path work = test::scratchPath("interrupt_" + name);
    fs::remove_all(work);
    fs::create_directories(work);
    const fs::path straight = work / "straight", cut = work / "cut";
    const test::ProcessResult full = test::runSwirl(runArgs(straight), work / "straight.txt");
    ASSERT_EQ(full.exitCode, 0) << full.output;
    const std::string lastFrame = "particles.0019.ply";  // 1 + 0.6 s · 30 fps
    ASSERT_TRUE(fs::exists(straight / lastFrame));

    const pid_t pid = test::startSwirl(runArgs(cut), work / "cut.txt");
    // Interrupt once the run has made progress: frame 4 (t = 0.1 s) is on disk.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!fs::exists(cut / "particles.0004.ply") && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ASSERT_EQ(kill(pid, signal), 0);
    const test::ProcessResult stopped = test::waitSwirl(pid, work / "cut.txt");
    ASSERT_EQ(stopped.exitCode, expectedExit) << stopped.output;
    EXPECT_NE(stopped.output.find("wrote checkpoint"), std::string::npos) << stopped.output;
    EXPECT_NE(stopped.output.find("continue with: swirl resume " + cut.string()), std::string::npos) << stopped.output;
    bool haveCheckpoint = false;
    for (const std::string& n : test::listDirectory(cut)) haveCheckpoint |= n.rfind("checkpoint.", 0) == 0;
    EXPECT_TRUE(haveCheckpoint);
    EXPECT_TRUE(fs::exists(cut / "particles.0004.ply"));
    ASSERT_FALSE(fs::exists(cut / lastFrame)) << "the run ended before the signal arrived";

    const test::ProcessResult resumed = test::runSwirl({"resume", cut.string(), "--quiet"}, work / "resume.txt");
    ASSERT_EQ(resumed.exitCode, 0) << resumed.output;
    // Every frame, not only the last, is the uninterrupted run's.
    for (int f = 1; f <= 19; ++f) {
        char frame[32];
        std::snprintf(frame, sizeof frame, "particles.%04d.ply", f);
        ASSERT_TRUE(fs::exists(cut / frame)) << frame;
        EXPECT_EQ(test::readFile(cut / frame), test::readFile(straight / frame)) << frame << " differs from the uninterrupted run's";
    }
    fs::remove_all(work);
}

}  // namespace

TEST(Interrupt, SigintWritesACheckpointAndResumeFinishesTheRunBitIdentically) {
    checkInterruptAndResume(SIGINT, 130, "sigint");
}

TEST(Interrupt, SigtermExitsWith143AfterItsCheckpoint) {
    checkInterruptAndResume(SIGTERM, 143, "sigterm");
}

// A run with `--checkpoint-every` keeps the last two checkpoints (docs/checkpoints.md), and `swirl resume FILE`
// from the older one rewrites what came after it: the floating-bodies scene (a dynamic box and ball, a motor
// paddle) to 0.4 s with a checkpoint every 20 steps; in a copy of its output the last particle frame is
// overwritten and the last bodies.csv row dropped; resuming from the older checkpoint must give both back byte
// for byte, with no row twice (same binary, one thread).
TEST(Resume, FromTheOlderKeptCheckpointRewritesTheFramesAndBodiesCsvAfterIt) {
    const fs::path work = test::scratchPath("resume_older");
    fs::remove_all(work);
    fs::create_directories(work);
    const fs::path straight = work / "straight", copy = work / "copy";
    const test::ProcessResult run = test::runSwirl(
        {"run", test::sourcePath("assets/scenes/floating_bodies_2d.json"), "--set", "simulation.particle_radius=0.01",
         "--end-time", "0.4", "--checkpoint-every", "20", "--threads", "1", "--quiet", "--out", straight.string()},
        work / "run.txt");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    std::vector<std::string> checkpoints, frames;
    for (const std::string& n : test::listDirectory(straight)) {
        if (n.rfind("checkpoint.", 0) == 0) checkpoints.push_back(n);
        if (n.rfind("particles.", 0) == 0) frames.push_back(n);
    }
    std::sort(checkpoints.begin(), checkpoints.end());
    std::sort(frames.begin(), frames.end());
    ASSERT_EQ(checkpoints.size(), 2u) << "the last two checkpoints are kept";
    ASSERT_FALSE(frames.empty());
    fs::copy(straight, copy, fs::copy_options::recursive);
    const std::string bodies = test::readFile(straight / "bodies.csv");
    const std::size_t lastRow = bodies.rfind('\n', bodies.size() - 2);
    ASSERT_NE(lastRow, std::string::npos);
    { std::ofstream(copy / "bodies.csv", std::ios::binary | std::ios::trunc) << bodies.substr(0, lastRow + 1); }
    { std::ofstream(copy / frames.back(), std::ios::binary | std::ios::trunc) << "overwritten"; }

    const test::ProcessResult resumed =
        test::runSwirl({"resume", (copy / checkpoints.front()).string(), "--quiet"}, work / "resume.txt");
    ASSERT_EQ(resumed.exitCode, 0) << resumed.output;
    EXPECT_EQ(test::readFile(copy / "bodies.csv"), bodies) << "bodies.csv after the resume";
    EXPECT_EQ(test::readFile(copy / frames.back()), test::readFile(straight / frames.back())) << frames.back();
    fs::remove_all(work);
}
