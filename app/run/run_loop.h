// The run loop of `swirl run` and `swirl resume`: steps a built scene to its end time, writes each frame's
// outputs, checks the run-time guards after every step, writes checkpoints, stops cleanly on SIGINT/SIGTERM,
// and reports (stderr, summary JSON). runner.cpp prepares a RunSession (from a scene or a checkpoint) and
// hands it to runSession.
#pragma once

#include "app/output/frame_outputs.h"
#include "app/run/checkpoint.h"
#include "app/run/runner.h"
#include "fluid/step_guard.h"

#include <memory>
#include <string>

namespace swirl {

// A run ready to step: the scene, where it writes, and how it was started (recorded in its checkpoints).
struct RunSession {
    RunOptions opt;
    Json resolved;
    BuiltScene scene;
    std::unique_ptr<FrameOutputs> exporters;
    std::string outDir;
    int threads = 1;
    double endTime = 0;        // s
    long checkpointEvery = 0;  // steps; 0: none
    Json record;               // RunProgress::run
};

// The stop message of a guard: what, where, when, and what to try (`swirl run` prints it; the Python module
// raises it).
std::string describeViolation(const GuardViolation& g, const Simulation& sim);
// The error of a step whose solver reported NaN or Inf (errors, fastest speed); empty when all is finite.
std::string nonFiniteStepError(const Simulation& sim);

// Runs the session to its end (continuing `resume` when given); returns the process exit code.
int runSession(RunSession& session, const CheckpointFile* resume);

}  // namespace swirl
