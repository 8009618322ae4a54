// Positions, velocities and densities of a particle set: taken from a live simulation or read back from a
// PLY frame (ply_writer.h), for the analysis tools (sampling, cavity field) to work on either.
#pragma once

#include "fluid/simulation.h"

#include <vector>

namespace swirl {

struct ParticleData {
    std::vector<Vec3> x, v;
    std::vector<Real> density;
};
ParticleData particleData(const Simulation& sim);

}  // namespace swirl
