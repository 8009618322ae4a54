// `swirl run`: a scene from start to end time, headless, with progress, per-frame outputs and a summary.
#pragma once

#include "app/scene.h"

#include <string>
#include <vector>

namespace swirl {

struct RunOptions {
    std::string scenePath;
    std::string outDir;                  // default: out/<scene file stem>
    std::vector<std::string> overrides;  // --set path=value
    double endTime = -1;                 // s; < 0: the scene's end_time
    int threads = 0;                     // 0: all cores
    std::string summaryPath;             // JSON summary, optional
    bool quiet = false;
    long checkpointEvery = -1;           // steps between checkpoints; 0: none; < 0: the scene's outputs.checkpoint_every
};

// `swirl resume`: continues a run from a checkpoint to the end the run was started with.
struct ResumeOptions {
    std::string path;       // a run's output directory (its newest checkpoint) or a checkpoint file
    std::string scenePath;  // the scene file, if it moved since the run started (default: the recorded path)
    int threads = 0;        // 0: the count the checkpoint was written with (bit-identical continuation)
    bool quiet = false;
};

// Exit codes of a run stopped by a signal after writing its checkpoint: 128 + signal number, as a shell
// reports a process killed by it.
constexpr int kExitInterrupted = 130;  // SIGINT
constexpr int kExitTerminated = 143;   // SIGTERM

// Statistics over a run, filled step by step.
struct RunStatistics {
    long steps = 0;
    long pressureIterationsSum = 0, divergenceIterationsSum = 0;
    int pressureIterationsMax = 0, divergenceIterationsMax = 0;
    double densityErrorSum = 0, densityErrorMax = 0;
    double divergenceErrorSum = 0, divergenceErrorMax = 0;
    long pressureCappedSteps = 0, divergenceCappedSteps = 0;
    long cgFallbackSteps = 0;  // steps in which a CG solve diverged and Jacobi finished it
    double minDt = 1e300, maxDt = 0;

    void add(const StepReport& r);
};

// Summary JSON of a finished (or failed) run.
Json makeSummary(const BuiltScene& scene, const RunStatistics& stats, const Diagnostics& d, double wallSeconds,
                 int framesWritten, int threads, bool nanDetected);

// Runs the scene; returns the process exit code (0 on success) and prints what went wrong otherwise.
int runScene(const RunOptions& options);
// Resumes a run; the exit codes of runScene, and 2 (nothing written) for an unusable checkpoint.
int resumeRun(const ResumeOptions& options);

}  // namespace swirl
