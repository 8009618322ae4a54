// Level-set surface from an anisotropic colour field (Yu & Turk 2013, "Reconstructing surfaces of particle-based
// fluids using anisotropic kernels", §4–5):
//   c(x) = Σ_i W_i(x − x̃_i) / S,   W_i(d) = det(A_i)⁻¹ k(dᵀ G_i d),   G_i = Q_i (A_i R)⁻² Q_iᵀ,
// with k(s²) = max(0, 1 − s²)³ (Zhu & Bridson's kernel, as the rest of the field surface), S the sum of k over the
// full resting lattice (so c = 1 inside calm water) and the surface at c = 0.3 (a lone particle's at 1.3 r).
// - x̃_i = x_i + λ (x̄_i − x_i): the centres smoothed towards their neighbours' kernel-weighted mean x̄_i within R
//   (w_ij = k(|x_j − x_i|² / R²), §5).
// - Q_i, A_i: the principal axes of the neighbours' weighted covariance within 2R (Yu & Turk's neighbourhood of
//   twice the kernel's radius; over R alone, ~20 neighbours, the axes are noisy from particle to particle),
//   C_i = Σ_j w'_ij (x_j − x̄'_i)(x_j − x̄'_i)ᵀ / Σ_j w'_ij with w'_ij = k(|x_j − x_i|² / (2R)²) and x̄'_i its weighted
//   mean, and their lengths √(σ_k / σ_max), at least 1 / k_r (§4). Yu & Turk scale the kernel by the eigenvalues
//   σ themselves; their square roots keep the axes in proportion to the neighbourhood's spread (and measured
//   smoother: docs/outputs.md). The longest axis is R, so no kernel reaches beyond the isotropic one's support.
// - Particles with fewer than N_ε = 6 neighbours within R (drops, threads) get the isotropic kernel of radius
//   k_n R, k_n = ½, weight k_n⁻³ (Yu & Turk's k_n); particles that did not seed the band mask (full
//   neighbourhoods, far from any surface) the isotropic kernel of radius R, centre unsmoothed.
// On a flat face or a sheet the kernels flatten across it, so the surface follows the top layer rather than
// rounding over R, and a sheet two particles thick stays closed and smooth.
// The rest of the pipeline is field_surface.h's: redistanced to |∇φ| = 1, clipped to the tanks, each piece offset
// to its own particles' volume.
#pragma once

#include "app/render/vdb_export.h"

namespace swirl {

struct YuTurkSettings {
    double smoothingRadius = 0;     // R, m: the covariance's neighbourhood and the kernels' longest axis (> 0)
    double anisotropyRatio = 4;     // k_r: longest over shortest kernel axis at most (≥ 1; 1: isotropic kernels)
    double centreSmoothing = 0.9;   // λ in [0, 1]: the centres' Laplacian smoothing (Yu & Turk's 0.9)
};

// Narrow-band SDF of voxel size dx (m) and half width halfWidth (voxels), named "surface", grid class level set;
// φ < 0 inside. Tanks (boxes, m) clip it as in buildZhuBridsonSurface; `stages` as there.
openvdb::FloatGrid::Ptr buildYuTurkSurface(const ParticleView& p, double dx, double halfWidth, const YuTurkSettings& s,
                                           const std::vector<Aabb>& tanks = {}, StageTimer* stages = nullptr);

}  // namespace swirl
