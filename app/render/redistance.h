#pragma once

#include <openvdb/openvdb.h>

namespace swirl {

// Makes φ a signed distance (|∇φ| = 1) on the active voxels of `grid` out to `band` (m) from its zero crossing,
// without moving the crossing.
//
// Contract:
// - The crossing is read from the active voxels only: a voxel is on the interface when an active face neighbour
//   has the other sign, and keeps the first-order distance h / √(Σ_axes 1/d_a²), d_a = φ / (φ − φ_n) the
//   fraction of the voxel to the crossing along axis a (the same initial value as OpenVDB's fast sweeping).
//   Inactive voxels are unknown, not "outside": an active region that ends inside the water (a band mask that
//   does not reach the deep interior) gets no surface where it ends. OpenVDB's `sdfToSdf` reads the inactive
//   voxels' background there and puts a spurious hollow shell ~φ = −0.2 voxels a few voxels under every body of
//   water (docs/performance.md).
// - Every other active voxel gets the Godunov upwind solution of |∇φ| = 1 (Zhao 2005's update) from its active
//   face neighbours, iterated (Jacobi, so the result does not depend on the thread count) to the exact fixed
//   point for every |φ| < band: each update adds at least h/√3 to the least neighbour it uses, so
//   ⌈√3 band / h⌉ + 1 sweeps suffice, and the loop stops earlier once nothing changes.
// - Voxels not reached within the band keep their sign and get ±band; inactive voxels are not touched.
// - The grid's voxels must be cubes (h = voxel size, m). φ < 0 inside.
void redistanceNarrowBand(openvdb::FloatGrid& grid, float band);

}  // namespace swirl
