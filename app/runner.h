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
};

// Statistics over a run, filled step by step.
struct RunStatistics {
    long steps = 0;
    long pressureIterationsSum = 0, divergenceIterationsSum = 0;
    int pressureIterationsMax = 0, divergenceIterationsMax = 0;
    double densityErrorSum = 0, densityErrorMax = 0;
    double divergenceErrorSum = 0, divergenceErrorMax = 0;
    long pressureCappedSteps = 0, divergenceCappedSteps = 0;
    double minDt = 1e300, maxDt = 0;

    void add(const StepReport& r);
};

// Summary JSON of a finished (or failed) run.
Json makeSummary(const BuiltScene& scene, const RunStatistics& stats, const Diagnostics& d, double wallSeconds,
                 int framesWritten, int threads, bool nanDetected);

// Runs the scene; returns the process exit code (0 on success) and prints what went wrong otherwise.
int runScene(const RunOptions& options);

}  // namespace swirl
