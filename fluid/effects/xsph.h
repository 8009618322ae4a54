// XSPH velocity smoothing (Monaghan 1989, 1992; paper Section 5):
//   v̂_i = v_i + ε Σ_j (m_j/ρ_j)(v_j − v_i) W_ij  + ε Σ_b ψ_b (v_b − v_i) W_ib,
// applied after the non-pressure accelerations and before the constant-density solve, which then
// removes any compression the smoothing causes. The fluid part is pairwise antisymmetric (up to the
// m/ρ weights), so it conserves linear momentum; the boundary part lets walls drag the fluid gently.
#pragma once

#include "fluid/effect.h"
#include "fluid/particle_store.h"

namespace swirl {

class Xsph final : public Effect {
public:
    explicit Xsph(double epsilon) : epsilon_(epsilon) {}  // ε, 1 (paper: 0.002)
    std::string name() const override { return "xsph"; }
    StageHook hooks() const override { return StageHook::BeforePressure; }
    void attach(Simulation& sim) override;
    void beforePressure(Simulation& sim) override;

private:
    double epsilon_;
    Field<Vec3>* dv_ = nullptr;  // scratch: the smoothing increment, so the update reads old velocities
};

}  // namespace swirl
