// Level-set surface from the particles' own SPH field (Zhu & Bridson 2005, "Animating sand as a fluid", §3):
//   φ(x) = |x − x̄(x)| − r̄,   x̄(x) = Σ_i k_i x_i / Σ_i k_i,   k_i = k(|x − x_i| / R),   k(s) = max(0, 1 − s²)³,
// with R the smoothing radius (m) and r̄ (m) chosen so that a flat face of the resting lattice (spacing 2r) lies, on
// average, r beyond the outer centres, where a fluid block's face is (so volume is kept). Unlike the union of
// spheres, x̄ averages the lattice out, so calm water is flat; a lone particle keeps a sphere of radius r̄ and a
// sheet of two layers keeps φ < 0 on its mid-plane, so drops and sheets survive.
// Only the band is rasterised: particles whose kernel sum Σ_j k(|x_i − x_j| / R) falls below 90 % of the full
// lattice's (the outer layer and anything splashing) seed a mask dilated by r̄ + the band; φ is evaluated there
// from every particle within R, the rest of the grid is sign-filled. φ is then renormalised to a distance
// (|∇φ| = 1) by first-order sweeps.
#pragma once

#include "app/render/vdb_export.h"

namespace swirl {

// Narrow-band SDF of voxel size dx (m) and half width halfWidth (voxels); smoothingRadius R (m) > 0.
// φ < 0 inside; named "surface", grid class level set. Empty input: an empty level set. With tanks (boxes, m,
// the fluid's containers) the surface is clipped to their union: φ = max(φ, φ_tanks), so water meets each wall
// at its face, and the per-piece volume offset moves only the free surface. With `stages`, each stage's wall time
// is added to it (field_surface::buildFieldSurface).
openvdb::FloatGrid::Ptr buildZhuBridsonSurface(const ParticleView& p, double dx, double halfWidth, double smoothingRadius,
                                               const std::vector<Aabb>& tanks = {}, StageTimer* stages = nullptr);

// r̄ / r for R / r: the mean of |x − x̄(x)| / r over a lattice cell at height r above a flat face of the lattice
// (midpoint quadrature), so that the zero crossing sits r beyond the outer centres on average.
double zhuBridsonRadiusOverR(double smoothingRadiusOverR);

}  // namespace swirl
