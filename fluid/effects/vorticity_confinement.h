// Vorticity confinement for SPH (Macklin & Müller 2013, after Fedkiw et al. 2001), the paper's VCSPH:
//   ω_i = (∇×v)_i (positive curl: Fedkiw's convention), N_i = ∇|ω|_i / |∇|ω|_i|, a_i += ε (N_i × ω_i).
// N points toward the vortex centre, so N × ω accelerates the flow along its rotation and adds kinetic
// energy (the paper's Fig. 4; a test checks the sign, since −curl would damp instead).
// Two neighbour passes: the curl, then the gradient of its magnitude and the force.
#pragma once

#include "fluid/effect.h"
#include "fluid/particle_store.h"

namespace swirl {

class VorticityConfinement final : public Effect {
public:
    explicit VorticityConfinement(double epsilon) : epsilon_(epsilon) {}  // ε, m/s (paper Fig. 2: 0.1)
    std::string name() const override { return "vorticity_confinement"; }
    StageHook hooks() const override { return StageHook::Accelerations; }
    void attach(Simulation& sim) override;
    void addAccelerations(Simulation& sim) override;

private:
    double epsilon_;
    Field<Vec3>* curl_ = nullptr;  // scratch: ∇×v
    Field<Real>* norm_ = nullptr;  // scratch: |∇×v|
};

}  // namespace swirl
