#include "fluid/effects/gravity.h"

#include "fluid/simulation.h"

namespace swirl {

void Gravity::attach(Simulation& sim) { sim.setGravity(g_); }

void Gravity::addAccelerations(Simulation& sim) {
    Vec3* a = sim.fluid().get<Vec3>("a").data();
    const Vec3 g = g_.cast<Real>();
    forEachParticle(sim.fluid().size(), [&](std::size_t i) { a[i] += g; });
}

}  // namespace swirl
