// `swirl run`: a scene from start to end time, headless, with progress, per-frame outputs and a summary.
#pragma once

#include "app/exit_codes.h"
#include "app/run/run_statistics.h"
#include "app/scene/scene.h"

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

// Summary JSON of a finished (or failed) run.
Json makeSummary(const BuiltScene& scene, const RunStatistics& stats, const Diagnostics& d, double wallSeconds,
                 int framesWritten, int threads, bool nanDetected);

// Runs the scene; returns the process exit code (0 on success) and prints what went wrong otherwise.
int runScene(const RunOptions& options);
// Resumes a run; the exit codes of runScene, and 2 (nothing written) for an unusable checkpoint.
int resumeRun(const ResumeOptions& options);

}  // namespace swirl
