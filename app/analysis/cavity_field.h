// The lid-driven cavity as a field: velocity resampled on a regular grid (sampling.h's normalised SPH
// interpolation), the stream function, its vortex centres, and a picture like the paper's Fig. 2.
//
// Stream function: u = ∂ψ/∂y, v = −∂ψ/∂x with ψ = 0 on the walls, integrated from the bottom wall along y
// and from the left wall along x and averaged (each path alone accumulates the sampling noise of one
// direction). With the lid moving in +x, the primary vortex turns clockwise and is a minimum of ψ
// (Ghia et al. 1982: ψ = −0.1034 at (0.6172, 0.7344) for Re = 100, −0.1179 at (0.5313, 0.5625) for
// Re = 1000, Table III); corner vortices turn the other way and are maxima.
#pragma once

#include "app/output/image.h"
#include "app/analysis/sampling.h"

#include <vector>

namespace swirl {

struct CavityField {
    int n = 0;                            // cells per side; cell (i, j) centre at ((i + ½)/n, (j + ½)/n)
    std::vector<Vec3d> velocity;          // over the lid speed, row j · n + i, unit-cavity coordinates
    std::vector<double> streamFunction;   // ψ over (lid speed · L)
    double at(const std::vector<double>& f, int i, int j) const { return f[std::size_t(j) * n + i]; }
};

// Samples a cavity of edge `size` with lower-left corner `origin` on an n × n grid.
CavityField sampleCavityField(const ParticleData& p, const CubicSplineKernel& kernel, const Vec3d& origin,
                              double size, double lidSpeed, int n);

struct VortexCentre {
    double x = 0, y = 0;   // unit-cavity coordinates
    double psi = 0;        // stream function there (over lid speed · L)
    int sense = 0;         // −1 clockwise (ψ minimum), +1 counter-clockwise (maximum)
    const char* where = "";  // "primary", "top-left", "bottom-left", "bottom-right", "top-right", "interior"
};

// Strict local extrema of ψ over a 5 × 5 window with |ψ| ≥ `threshold` × the strongest |ψ|, refined to
// sub-cell position by a quadratic fit, strongest first; of extrema closer than `minSeparation` (unit
// cavity) only the strongest is kept (a corner vortex is ≳ 0.1 L across). The default threshold, 0.2 %,
// sits above the sampling noise of a 50 × 50-particle cavity (measured: spurious extrema up to 0.17 %
// next to the walls); Ghia's Re = 1000 corner vortices are 0.2–1.5 % of the primary, Re = 100's 0.001 %.
std::vector<VortexCentre> findVortexCentres(const CavityField& f, double minSeparation = 0.08, double threshold = 2e-3);

// Speed (colour) with streamlines (iso-lines of ψ, 20 levels on each side of zero, finer near zero so the
// weak corner vortices show), `pixels` square.
Image renderCavityField(const CavityField& f, int pixels);

}  // namespace swirl
