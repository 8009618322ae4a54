// What a run may expect before it starts: the speed blow-up guard of fluid/step_guard.h and the pre-run estimate,
// both from the scene's speed scale (app/scene/speed_scale.h), the longest stable Δt, and the estimate printed at
// the start of a run.
#pragma once

#include "app/scene/scene.h"
#include "app/scene/speed_scale.h"
#include "fluid/simulation.h"
#include "fluid/step_guard.h"

#include <string>

namespace swirl {

class RigidCoupling;

// A particle faster than this has been accelerated by an instability, not by the scene: 5× the speed
// scale (25× the kinetic energy per unit mass). Splash jets measured in the stress suite reach 1.3–1.7×
// (a dam break in a 16 m tank: 17.7 m/s against 14 m/s free fall; a 1500 RPM paddle: 40 m/s against a
// 23.6 m/s tip speed).
inline double blowUpSpeed(double speedScale) { return 5 * speedScale; }

// s: the longest Δt_max measured stable under gravity g at particle radius r, 0.2 √(r/g). Measured: 2D columns
// and dam breaks 30–73 particles deep gained energy or exploded at 5 ms for r = 1, 2 and 5 mm and stayed
// stable at 2 ms; at r = 1 cm, 5 ms is stable. Infinite without gravity.
double longestStableStep(const Simulation& sim);

// The run-time guards of a built scene (fluid/step_guard.h): a leak is an error only where the fluid has no way
// out (BuiltScene::closedDomain); the speed limit is blowUpSpeed of the scene's speed scale. `swirl run` and
// the accuracy study stop on the same guards.
StepGuardSettings runGuardSettings(const BuiltScene& scene);

// "42s", "3m07s", "2h05m"; "?" for a negative or non-finite duration (s).
std::string formatDuration(double seconds);

// What a run will take, estimated before its first step. Memory: the process's resident memory now plus what the
// first neighbor search and an emitter will still allocate (Simulation::pendingMemoryBytes); within 25 % of the
// peak at 10k–12M particles (tests/unit/run_estimate_test.cpp, docs/scenes.md). Time: the CFL steps at a speed
// that starts at the scene's initial speed and grows at 2 g up to sceneSpeedScale, times a cost per step and per
// particle-step measured on the shipped scenes; an order of magnitude (docs/scenes.md compares it with the
// runs), which the progress line's ETA refines.
struct RunEstimate {
    double memoryBytes = 0;
    double residentBytes = 0;  // of the process when estimated; memoryBytes - residentBytes is still to come
    double steps = 0;
    double wallSeconds = 0;  // on 2 cores
};
RunEstimate estimateRun(const Simulation& sim, const RigidCoupling* rigid, double endTime);

// Before the first step: warnings for a Δt_max beyond longestStableStep or a viscous limit below Δt_min, and the
// estimate (stderr).
void printRunEstimate(const Simulation& sim, const RunEstimate& estimate);

}  // namespace swirl
