// Akinci et al. 2012 boundary particles: one layer of samples on the wall surface, each with the volume
//   ψ_b = 1 / Σ_k W_bk   (sum over boundary neighbors k, b included),
// which makes a densely sampled wall contribute as much to a fluid particle's density as the missing fluid
// would, and keeps unevenly sampled walls (edges, corners) from over- or under-counting.
//
// The boundary store holds x (m), v (m/s) and "volume" ψ (m³, unit depth in 2D). Static walls are sampled
// here; the coupling layer adds the particles of rigid bodies to the same store.
#pragma once

#include "fluid/kernel.h"
#include "fluid/neighborhood.h"
#include "fluid/particle_store.h"

#include <vector>

namespace swirl {

struct BoxWall {
    Aabb box;              // m
    bool openTop = false;  // no wall at box.max.y (an open tank)
};

// Distance (m) by which wall samples sit outside the wall surface. A single Akinci layer placed on the
// surface itself over-counts: a fluid lattice that fills the tank to its walls (first centres r from the
// wall) then starts at 1.55 ρ0 in its first row, and the solver pushes the fluid off the wall. Measured
// on a lattice at spacing 2r with cubic-spline support 4r (tests/unit/density_test.cpp checks it), the
// first row is at ρ0 (within 0.1 % in 3D, 0.2 % in 2D; corners within 0.6 %) when the layer lies 2.2r
// (3D) or 2.22r (2D) from the first row's centres, i.e. 1.2r / 1.22r beyond the surface.
inline double akinciWallOffset(double particleRadius, int dimension) {
    return (dimension == 2 ? 1.22 : 1.2) * particleRadius;
}

// Samples of a box surface with spacing at most `spacing` along each face (a rectangle outline in 2D).
std::vector<Vec3> sampleBoxSurface(const BoxWall& wall, double spacing, int dimension);

// Registers the boundary fields (x, v, volume) in `store`.
void registerBoundaryFields(ParticleStore& store);

// ψ_b = 1 / Σ_k W_bk over all boundary particles, using `grid` built from the boundary positions.
void computeBoundaryVolumes(ParticleStore& boundary, const CellGrid& grid, const CubicSplineKernel& kernel);
// The same for the boundary particles listed in `subset` only (moving bodies and the walls near them).
void computeBoundaryVolumes(ParticleStore& boundary, const CellGrid& grid, const CubicSplineKernel& kernel,
                            const Index* subset, std::size_t count);

}  // namespace swirl
