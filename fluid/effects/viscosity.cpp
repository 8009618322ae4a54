#include "fluid/effects/viscosity.h"

#include "fluid/simulation.h"
#include "fluid/sph_operators.h"

namespace swirl {

void Viscosity::addAccelerations(Simulation& sim) {
    const Real h2 = sim.kernel().supportRadius() * sim.kernel().supportRadius();
    const OperatorContext ops{sim.fluidNeighbors(),
                              sim.boundaryNeighbors(),
                              sim.fluid().get<Vec3>("x").data(),
                              sim.fluid().get<Real>("density").data(),
                              sim.particleMass(),
                              sim.boundary().get<Vec3>("x").data(),
                              sim.boundary().get<Real>("volume").data(),
                              sim.restDensity(),
                              h2};
    const Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Vec3* vb = sim.boundary().get<Vec3>("v").data();
    Vec3* a = sim.fluid().get<Vec3>("a").data();
    const Real nu = Real(nu_);
    forEachParticle(sim.fluid().size(), [&](std::size_t i) { a[i] += nu * laplacian(ops, i, v, vb); });
}

}  // namespace swirl
