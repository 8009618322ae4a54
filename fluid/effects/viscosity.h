// Kinematic viscosity ν Δv with the SPH Laplacian of the paper's Section 4 (Monaghan 1992; Ihmsen et al.
// 2014). Walls enter with their own velocity, so they drag the fluid (a no-slip-like wall friction).
#pragma once

#include "fluid/effect.h"
#include "fluid/parallel.h"

namespace swirl {

class Viscosity final : public Effect {
public:
    explicit Viscosity(double nu) : nu_(nu) {}  // ν, m²/s
    std::string name() const override { return "viscosity"; }
    StageHook hooks() const override { return StageHook::Accelerations; }
    double diffusivity() const override { return nu_; }
    void addAccelerations(Simulation& sim) override;

private:
    double nu_;
    ChunkReducer<PowerSums> powerReducer_;  // the lid's power and the dissipation, when the accounting is on
};

}  // namespace swirl
