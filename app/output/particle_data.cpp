#include "app/output/particle_data.h"

namespace swirl {

ParticleData particleData(const Simulation& sim) {
    return {sim.fluid().get<Vec3>("x").values(), sim.fluid().get<Vec3>("v").values(),
            sim.fluid().get<Real>("density").values()};
}

}  // namespace swirl
