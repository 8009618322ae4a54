// Post-processing: SPH-normalised interpolation of particle data at arbitrary points,
//   A(p) = Σ_j V_j A_j W(p − x_j) / Σ_j V_j W(p − x_j),   V_j = m_j / ρ_j,
// and the lid-driven-cavity centre lines of Ghia et al. (1982).
#pragma once

#include "app/output/particle_data.h"
#include "fluid/simulation.h"

#include <string>
#include <vector>

namespace swirl {


// Velocity at each point (zero where no particle is within the kernel support). Equal particle masses
// cancel in the normalised sum, so only the densities are needed. Brute force over the particles per point:
// meant for a few hundred probe points, not for whole grids.
std::vector<Vec3d> sampleVelocity(const ParticleData& p, const CubicSplineKernel& kernel,
                                  const std::vector<Vec3d>& points);

// One published centre-line profile: coordinates along the line and the velocity component there.
struct ReferenceProfile {
    std::vector<double> position, value;
};

// Reads a Ghia et al. (1982) table as shipped in ../shared/reference ('#' comment lines, then a header
// "grid_j,y,u_Re100,u_Re400,u_Re1000"), the column for Reynolds number `re`.
ReferenceProfile readGhiaProfile(const std::string& csvPath, int re);

struct ProfileError {
    double l2 = 0, max = 0;  // in units of the lid speed
    std::vector<double> sampled;
};

// u along x = x0 (vertical centre line, `vertical`) or v along y = y0 of a unit cavity whose lower-left
// corner is `origin` and edge `size`, against the reference (given in unit-cavity coordinates).
ProfileError compareCentreline(const ParticleData& p, const CubicSplineKernel& kernel, const ReferenceProfile& ref,
                               bool vertical, const Vec3d& origin, double size, double lidSpeed);

// The same in two parts, for time averages of a flow that is steady only on average (SPH particle noise):
// the centre-line component over the lid speed at the reference's positions, and the error of a
// (possibly averaged) profile against the reference (end points on the walls excluded).
std::vector<double> sampleCentreline(const ParticleData& p, const CubicSplineKernel& kernel,
                                     const ReferenceProfile& ref, bool vertical, const Vec3d& origin, double size,
                                     double lidSpeed);
ProfileError profileError(std::vector<double> sampled, const ReferenceProfile& ref);

}  // namespace swirl
