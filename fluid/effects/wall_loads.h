// Pressure loads on parts of the boundary: the force and moment that the fluid's pressure puts on the
// boundary samples (static walls, obstacles and bodies alike) inside given boxes, for force sensors and
// wall pressure sensors (app/output/probes.h). An effect only so that it can run between the density solve
// and the position update, where the solves' ∇W_ib are still those they applied; a scene without force
// probes never constructs it.
//
// The load of one step is exactly the opposite of the pressure impulse the step's two solves gave the fluid
// through those samples (fluid/dfsph.h), as a force over Δt:
//   F_R = Σ_i Σ_{b ∈ R} m k_i ψ_b ∇W_ib,   k_i = κ_i + (Δt_div / Δt) κ^v_i,
//   M_R = Σ_i Σ_{b ∈ R} (x_b − c_R) × m k_i ψ_b ∇W_ib,
// the sums the coupling layer applies to rigid bodies (DfsphSolver::addPressureReactions), so over a floor
// at rest F_R is the weight of the water above it. Viscous and XSPH drag on walls are not included.
// A region's sample reports the mean over the steps since its previous sample, Σ F_R Δt / Σ Δt: a single
// step's load carries the error the solves' tolerance leaves divided by Δt², which dominates a short step's
// (one landing on a frame or sample time; fluid/effects/pressure_average.h), while the impulse is what the
// fluid and the walls exchange. The loads are evaluated at every step.
#pragma once

#include "fluid/effect.h"
#include "fluid/types.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace swirl {

// A sampling schedule at `rateHz`: sample k is due at t_k = k / rate and is taken at the end of the step
// that reaches it (the step's own end time is what gets reported). Stateless: it depends on the step's
// start and end times only, so a resumed run samples where the uninterrupted one did.
struct SampleClock {
    double rateHz = 100;
    bool dueAtEndOf(double stepStart, double stepEnd) const {
        return std::floor(stepEnd * rateHz + 1e-6) > std::floor(stepStart * rateHz + 1e-6);
    }
};

// A box, possibly rotated: the points x with |(x − centre)·axis[a]| ≤ half[a] for a = 0, 1, 2.
struct OrientedBox {
    Vec3d centre{0, 0, 0};                                              // m
    Vec3d axis[3] = {Vec3d::UnitX(), Vec3d::UnitY(), Vec3d::UnitZ()};  // orthonormal
    Vec3d half{0, 0, 0};                                                // m: half extents along the axes
    static OrientedBox of(const Aabb& b) { return {0.5 * (b.min + b.max), {Vec3d::UnitX(), Vec3d::UnitY(), Vec3d::UnitZ()}, 0.5 * (b.max - b.min)}; }
    bool contains(const Vec3d& p) const {
        const Vec3d d = p - centre;
        for (int a = 0; a < 3; ++a)
            if (std::abs(d.dot(axis[a])) > half[a]) return false;
        return true;
    }
};

struct LoadRegion {
    OrientedBox box;              // m: boundary samples whose centres lie inside
    Vec3d momentPoint{0, 0, 0};   // m: c_R, the point moments are taken about
    SampleClock clock;            // when the region's load is wanted
};

struct RegionLoad {
    Vec3d force{0, 0, 0};   // N (N/m in 2D), on the boundary
    Vec3d moment{0, 0, 0};  // N m (N m/m in 2D), about the region's moment point
    int samples = 0;        // boundary samples inside the box at the last evaluation
    double sampleVolume = 0;  // Σ ψ_b of those samples, m³ (m² in 2D): ψ_b ∝ the wall area a sample stands for
};

class WallLoads final : public Effect {
public:
    static constexpr int kMaxRegions = 64;  // one bit per region in a per-sample mask
    explicit WallLoads(std::vector<LoadRegion> regions);
    std::string name() const override { return "wall loads"; }
    StageHook hooks() const override { return StageHook::AfterPressure; }
    void attach(Simulation& sim) override;
    void afterPressure(Simulation& sim) override;
    std::vector<double> saveState() const override;  // per region: impulse of force and moment, window
    void restoreState(const std::vector<double>& state) override;

    // Per region: the mean over the window that ended at its last sample.
    const std::vector<RegionLoad>& loads() const { return loads_; }
    const std::vector<LoadRegion>& regions() const { return regions_; }

private:
    void markSamples(const Simulation& sim);
    void accumulate(Simulation& sim);

    std::vector<LoadRegion> regions_;
    std::vector<RegionLoad> loads_;
    std::vector<std::uint64_t> mask_;  // per boundary sample: bit R set when it lies in region R
    std::vector<Vec3d> partial_;       // [chunk][region][force, moment], summed in chunk order
    std::vector<Vec3d> totals_;        // [region][force, moment] of this step over the chunks (this process)
    std::vector<Vec3d> impulse_;       // [region][force, moment] Σ totals Δt over the region's window (N s, N m s)
    std::vector<Vec3d> reduced_;       // impulse_ summed over the processes, at a sample
    std::vector<double> window_;       // per region: Σ Δt since its last sample, s
    std::vector<bool> due_;            // per region: a sample is due at the end of this step
};

}  // namespace swirl
