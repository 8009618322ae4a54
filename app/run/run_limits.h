// Speed scale of a scene: the fastest flow its sources can drive, used for the pre-run time estimate and for
// the speed blow-up guard (fluid/step_guard.h).
#pragma once

#include "fluid/simulation.h"

namespace swirl {

class RigidCoupling;

// m/s: the largest of the free-fall speed √(2 g H) over the domain's height along g, the fluid's initial
// speed, the boundary samples' speeds (a lid), each emitter's inflow speed, and each body's surface speed
// (|v| + |Ω| R, a motor at its target speed). At least 1 m/s.
double sceneSpeedScale(const Simulation& sim, const RigidCoupling* rigid);

// A particle faster than this has been accelerated by an instability, not by the scene: 5× the speed
// scale (25× the kinetic energy per unit mass). Splash jets measured in the stress suite reach 1.3–1.7×
// (a dam break in a 16 m tank: 17.7 m/s against 14 m/s free fall; a 1500 RPM paddle: 40 m/s against a
// 23.6 m/s tip speed).
inline double blowUpSpeed(double speedScale) { return 5 * speedScale; }

// s: the longest Δt_max measured stable under gravity g at particle radius r, 0.2 √(r/g). Measured: 2D columns
// and dam breaks 30–73 particles deep gained energy or exploded at 5 ms for r = 1, 2 and 5 mm and stayed
// stable at 2 ms; at r = 1 cm, 5 ms is stable. Infinite without gravity.
double longestStableStep(const Simulation& sim);

}  // namespace swirl
