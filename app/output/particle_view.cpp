#include "app/output/particle_view.h"

namespace swirl {

ParticleView viewOf(const Simulation& sim) {
    const ParticleStore& f = sim.fluid();
    ParticleView v;
    v.size = f.size();
    v.position = f.get<Vec3>("x").data();
    v.velocity = f.get<Vec3>("v").data();
    v.density = f.get<Real>("density").data();
    if (f.has("micropolar.omega")) v.omega = f.get<Vec3>("micropolar.omega").data();
    v.radius = sim.settings().particleRadius;
    v.mass = sim.particleMass();
    v.restDensity = sim.restDensity();
    return v;
}

}  // namespace swirl
