// Micropolar fluid (Bender, Koschier, Kugelstadt & Weiler 2017, "A Micropolar Material Model for Turbulent SPH
// Fluids", eqs. 6–9):
//   Dv/Dt    = −∇p/ρ + ν Δv + (ν + ν_t) ∇×ω + f/ρ                       (6)
//   Θ Dω/Dt  = ζ Δω + (ν + ν_t)(∇×v − 2ω) + τ/ρ                          (7)
// which for ν = ζ = 0 are the inviscid equations (8)–(9). ω is a microrotation per particle,
// allocated only when the scene names this effect.
//
// Design note: the discrete forms.
// - Linear transfer: eq. (1) reads ρ Dv/Dt = ∇·T, so the term is (μ_t/ρ_i)(∇×ω)_i with μ_t = ρ0 ν_t. With
//   Price's symmetric curl (paper Section 4), (∇×ω)_i = −ρ_i Σ_j m_j (ω_i/ρ_i² + ω_j/ρ_j²) × ∇W_ij, the
//   ρ_i of the operator cancels the 1/ρ_i of eq. (1):
//       a_i = −ρ0 (ν + ν_t) Σ_j m_j (ω_i/ρ_i² + ω_j/ρ_j²) × ∇W_ij.
//   The pair term is symmetric in i, j apart from ∇W_ij = −∇W_ji, so m_i a_i(j) = −m_j a_j(i) exactly:
//   linear momentum is exchanged pairwise and conserved to round-off (tested).
// - Angular transfer: the curl of v is the discrete adjoint of the operator above,
//       c_i = (ρ0/ρ_i²) Σ_j m_j (v_i − v_j) × ∇W_ij  ≈ ∇×v,
//   chosen so that the power the ω-field receives from v is exactly what the v-field receives from ω
//   (Σ m_i v_i·a_i = ν_t Σ m_i ω_i·c_i, a summation by parts), as in the continuous model.
// - Boundary particles enter both sums with mass ψ_b ρ0, density ρ0 and their own v_b and Ω_b (zero for
//   static walls; a rigid body's velocity and angular velocity when the coupling layer sets them).
// - Laplacians (only when ν or ζ are set): paper Section 4.
// - XSPH on ω (Section 5, η) is folded into α as the rate (η/Δt') Σ_j (m_j/ρ_j)(ω_j − ω_i) W_ij with Δt'
//   the previous step's size, so that the whole model is one neighbour loop (as in the authors'
//   implementation); boundaries enter with Ω_b (a no-spin wall for static walls). After v += Δt a,
//   ω += Δt α (no neighbour loop).
//
// Stability note (derived, tested, measured; keep it in mind when choosing ν_t). Because the two curls
// are adjoint, the transfer's power is exactly P = Σ m v·a + Σ m Θ ω·α = 2 ν_t Σ m (ω·c − |ω|²), c ≈ ∇×v
// (ν = ζ = 0, no walls; test TransferPowerIsANegativeViscosityOnceOmegaFollowsTheCurl):
//     P = (ν_t/2) Σ m (|c|² − |c − 2ω|²).
// It is positive wherever |2ω − c| < |c|, which includes every ω the transfer has grown from rest along c;
// at eq. (9)'s fixed point ω = ½ c the model is a viscosity of −ν_t/2 on v. The classical micropolar
// model has the same transfer terms plus a (ν_t/2) Δv in eq. (8), which makes P ≤ 0; with eq. (6)'s
// ν Δv the model dissipates only for ν ≥ ν_t. The fastest growth is the divergence-free plane wave:
// Θλ² + 2ν_t λ − ν_t² k² = 0, one root growing at λ = ν_t (√(1 + Θk²) − 1)/Θ ≈ ν_t k/√Θ with
// |ω| = |v|/√Θ, i.e. kinetic = rotational energy (measured in the Re = 10000 cavity at 25 s: 192 J and
// 258 J, with ω only 5 % of ½ ∇×v; docs/cavity.md). What holds it in practice is the XSPH smoothing of
// ω (η, a damping of order η/Δt at the particle scale), SPH's numerical dissipation, and time: a dam
// break of a few seconds ends before the mode has grown, a closed cavity run for a minute does not.
// In a closed 2D box of 5 mm particles over 0.3 s (tests/unit/micropolar_test.cpp) ν_t = 0.05 loses
// energy like classical SPH, ν_t = 0.3 gains it (×2.7). The authors' implementation uses the same signs.
#pragma once

#include "fluid/effect.h"
#include "fluid/particle_store.h"

#include <algorithm>

namespace swirl {

struct MicropolarSettings {
    double transferCoefficient = 0.1;  // ν_t, m²/s (paper: 0.05–0.3)
    double microinertia = 2.0;         // Θ, m² (paper: 2)
    double omegaSmoothing = 0.125;     // η, 1: XSPH coefficient for ω (paper: 0.125)
    double viscosity = 0.0;            // ν, m²/s: adds ν Δv and raises the transfer to ν + ν_t
    double rotationalViscosity = 0.0;  // ζ, m²/s
    Vec3d torque{0, 0, 0};             // τ, N m/m³: external torque density
};

class Micropolar final : public Effect {
public:
    explicit Micropolar(const MicropolarSettings& s) : s_(s) {}
    std::string name() const override { return "micropolar"; }
    StageHook hooks() const override { return StageHook::Accelerations | StageHook::VelocityFilter; }
    void attach(Simulation& sim) override;
    double diffusivity() const override { return std::max(s_.viscosity, s_.rotationalViscosity / s_.microinertia); }
    // Linear transfer (+ ν Δv) into "a" and the angular acceleration α of eq. (7) with the ω-XSPH rate:
    // one neighbour loop.
    void addAccelerations(Simulation& sim) override;
    // ω += Δt α.
    void filterVelocities(Simulation& sim) override;

    const MicropolarSettings& settings() const { return s_; }

private:
    MicropolarSettings s_;
    Field<Vec3>* omega_ = nullptr;      // ω, 1/s
    Field<Vec3>* alpha_ = nullptr;       // scratch: Dω/Dt, 1/s²
    Field<Real>* inverseDensity_ = nullptr;  // scratch: 1/ρ, m³/kg, so the pair loop does not divide
};

}  // namespace swirl
