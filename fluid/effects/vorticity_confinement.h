// Vorticity confinement for SPH (Macklin & Müller 2013, after Fedkiw et al. 2001), the paper's VCSPH:
//   ω_i = (∇×v)_i (positive curl: Fedkiw's convention), N_i = ∇|ω|_i / |∇|ω|_i|, a_i += ε (N_i × ω_i).
// N points toward the vortex centre, so N × ω accelerates the flow along its rotation and adds kinetic
// energy (the paper's Fig. 4; a test checks the sign, since −curl would damp instead).
// Two neighbor passes: the curl, then the gradient of its magnitude and the force. ω is taken over the
// fluid neighbors only unless wallsInCurl is set (see there).
#pragma once

#include "fluid/effect.h"
#include "fluid/particle_store.h"

namespace swirl {

struct VorticityConfinementSettings {
    double epsilon = 0.1;      // ε, m/s (paper Fig. 2: 0.1)
    // Whether wall samples enter ω = ∇×v with their velocity. Off by default, as in Macklin & Müller (whose
    // fluid has no wall particles): with them the first row's ω holds the wall's shear sheet (a lid at
    // 1 m/s over r = 4.5 mm particles: |ω| ≈ 200 /s), N points at the wall, and ε (N × ω) drives the fluid
    // against the wall's motion; in the Re = 10000 cavity that turned the whole cavity against the lid
    // (docs/cavity.md). Fluid-only ω confines the flow's own vortices.
    bool wallsInCurl = false;
};

class VorticityConfinement final : public Effect {
public:
    explicit VorticityConfinement(const VorticityConfinementSettings& s) : s_(s) {}
    std::string name() const override { return "vorticity_confinement"; }
    StageHook hooks() const override { return StageHook::Accelerations; }
    void attach(Simulation& sim) override;
    void addAccelerations(Simulation& sim) override;

private:
    VorticityConfinementSettings s_;
    Field<Vec3>* curl_ = nullptr;  // scratch: ∇×v
    Field<Real>* norm_ = nullptr;  // scratch: |∇×v|
};

}  // namespace swirl
