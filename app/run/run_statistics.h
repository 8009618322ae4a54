// Solver statistics over a run (iterations, errors, time steps), filled step by step; the summary JSON and
// checkpoints carry them.
#pragma once

#include "fluid/simulation.h"

namespace swirl {

// Statistics over a run, filled step by step.
struct RunStatistics {
    long steps = 0;
    long pressureIterationsSum = 0, divergenceIterationsSum = 0;
    int pressureIterationsMax = 0, divergenceIterationsMax = 0;
    double densityErrorSum = 0, densityErrorMax = 0;
    double divergenceErrorSum = 0, divergenceErrorMax = 0;
    long pressureCappedSteps = 0, divergenceCappedSteps = 0;
    long cgFallbackSteps = 0;  // steps in which a CG solve diverged and Jacobi finished it
    // Steps in which the density solve left part of a particle's compression for later (StepReport::limitedCompressions).
    long limitedCompressionSteps = 0;
    double minDt = 1e300, maxDt = 0;

    void add(const StepReport& r);
};

}  // namespace swirl
