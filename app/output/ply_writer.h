// Per-frame particle files: binary little-endian PLY with one float property per column
// (x y z vx vy vz density pressure; effects add theirs, e.g. wx wy wz for micropolar).
#pragma once

#include "app/output/particle_data.h"
#include "fluid/simulation.h"

#include <string>
#include <vector>

namespace swirl {

// The file's bytes (header + data) for the current state of the fluid (its owned particles).
std::string encodeParticlesPly(const Simulation& sim);
// The same for the first `count` particles of a store with x, v, density, dfsph.kappa (and micropolar.omega):
// a distributed run's particles gathered on rank 0. ρ0 (kg/m³) turns κ into the pressure column.
std::string encodeParticlesPly(const ParticleStore& fluid, std::size_t count, double rho0);

// A PLY of selected fluid particles (`indices`, the first `offenderCount` of them flagged offender = 1, the
// rest 0), with their store index as the float column `index`; `comment` lines go into the header. The
// run-time guards write diagnostic.ply with it.
std::string encodeParticleSubsetPly(const Simulation& sim, const std::vector<std::size_t>& indices,
                                   std::size_t offenderCount, const std::string& comment);

// Reads back a particle file written by swirl (or any binary little-endian PLY with float properties
// x y z vx vy vz density): the positions, velocities and densities. Throws std::runtime_error naming the
// file and what is wrong with it.
ParticleData readParticlesPly(const std::string& path);

// Atomically writes particles.NNNN.ply (1-based frame number, 4-digit padding) into `dir`; returns the path.
std::string writeParticleFrame(const Simulation& sim, const std::string& dir, int frame);
std::string writeParticleFrame(const ParticleStore& fluid, std::size_t count, double rho0, const std::string& dir, int frame);

}  // namespace swirl
