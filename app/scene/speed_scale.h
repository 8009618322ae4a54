// The speeds a built scene can produce, from what it is made of: gravity over the domain's height, the fluid's and
// the walls' initial speeds, the emitters' inflow and the bodies' surface speeds. The run guards take a speed far
// above this scale as an instability (app/run/run_limits.h), the pre-run estimate counts CFL steps with it, and the
// density solve removes an existing compression no faster than a share of it (fluid/settings.h,
// PressureSolverSettings::compressionCorrectionSpeed).
#pragma once

#include "fluid/simulation.h"

namespace swirl {

class RigidCoupling;

// m/s: √(2 g H), H the domain's height along g (0 without gravity): the largest drop a particle inside it can make.
double freeFallSpeed(const Simulation& sim);

// m/s: the speeds the scene has from its start, without the free fall: the fluid's and the boundary samples'
// speeds (a lid), each emitter's inflow speed, and each body's surface speed (|v| + |Ω| R, a motor at its target
// speed). At least 1 m/s.
double sceneInitialSpeed(const Simulation& sim, const RigidCoupling* rigid);

// m/s: the larger of freeFallSpeed and sceneInitialSpeed.
double sceneSpeedScale(const Simulation& sim, const RigidCoupling* rigid);

}  // namespace swirl
