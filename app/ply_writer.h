// Per-frame particle files: binary little-endian PLY with one float property per column
// (x y z vx vy vz density pressure; effects add theirs, e.g. wx wy wz for micropolar).
#pragma once

#include "fluid/simulation.h"

#include <string>

namespace swirl {

// The file's bytes (header + data) for the current state of the fluid.
std::string encodeParticlesPly(const Simulation& sim);

// Reads back a particle file written by swirl (or any binary little-endian PLY with float properties
// x y z vx vy vz density): the positions, velocities and densities. Throws std::runtime_error naming the
// file and what is wrong with it.
struct ParticleData;
ParticleData readParticlesPly(const std::string& path);

// Atomically writes particles.NNNN.ply (1-based frame number, 4-digit padding) into `dir`; returns the path.
std::string writeParticleFrame(const Simulation& sim, const std::string& dir, int frame);

}  // namespace swirl
