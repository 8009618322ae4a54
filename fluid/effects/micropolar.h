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
// - XSPH on ω (Section 5, η) is folded into α as the rate (η/Δt') Σ_j V_ij (ω_j − ω_i) W_ij with Δt'
//   the previous step's size, so that the whole model is one neighbor loop (as in the authors'
//   implementation). The pair volume is V_ij = ½ m (1/ρ_i + 1/ρ_j), not the paper's m_j/ρ_j: symmetric in
//   the pair, so the smoothing moves spin between particles and conserves Θ Σ m ω exactly (with m_j/ρ_j a
//   density difference makes or loses spin: measured, 4 % of what a spinning box gave the fluid came back
//   from nowhere, tests/unit/micropolar_body_spin_test.cpp). The two agree where ρ_i = ρ_j. Static walls
//   enter with ψ_b and their zero spin; moving bodies are exchanged with after the update, implicitly
//   (micropolar_body_spin.h). After v += Δt a, ω += Δt α (no neighbor loop).
// - Where the loop runs: as the DFSPH factors' pass (StageHook::Factors), which loads x_j and ∇W_ij anyway, so
//   the model costs part of a pass instead of a pass of its own. Its curl so reads v before the divergence
//   solve, whose correction is a discrete pressure gradient, curl-free in the continuum: on the 118k bench the
//   curl before and after that solve differ by 0.8–3.4 % (L1, over the run). `onePass = false` runs the loop
//   after the divergence solve, as the authors' library does, for ~3.5 ms more per step on that bench.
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
// energy like classical SPH, ν_t = 0.3 gains it (×2.7). The authors' implementation uses the same signs
// and gains energy too (docs/micropolar.md).
//
// Design note: the bounded mode (the default; "paper" runs eqs. 8–9 as printed).
// The paper's stated purpose for the transfer is to give back detail that numerical dissipation takes
// (Section 1). The bounded mode holds it to exactly that: each step the transfer terms (both curls, the
// −2ω relaxation) are scaled by one factor s ∈ [0, 1] so that the energy they add in the explicit update,
//     ΔE_t(s) = s A + s² B,   A = Δt Σ m (v·a_t + Θ ω·α_t + Θ Δt α_r·α_t),   B = ½ Δt² Σ m (|a_t|² + Θ |α_t|²)
// (a_t, α_t the transfer's accelerations, α_r the rest of Dω/Dt), never exceeds β times the energy the
// previous step lost to everything else (pressure solves, XSPH, ω smoothing, time integration):
//     D = E_before + ΔE_t + W − E_after,   E = Σ m (½|v|² − g·x + ½ Θ |ω|²),
// with W the work moving bodies did on the fluid (reported by the coupling), the energy emitters brought in
// less what sinks took out, a lid's work through XSPH and ν Δv and the torque τ's (reported by those effects),
// and the physical dissipation of ν Δv and ζ Δω (Simulation::physicalPower: the model's viscosity is the
// scene's physics, not numerics; given back, half of it would halve ν), taken per unit time:
// budget = β max(0, D) min(1, Δt/Δt_prev), β the restitution (0.5 by default, below).
// A step whose numerics added energy (D < 0) leaves a debt that later budgets pay first, so that over any
// run Σ ΔE_t ≤ Σ D: the fluid's energy never grows through the transfer beyond what the scene's numerics
// removed, and in a closed box E(t) ≤ E(0) up to one step's dissipation. A transfer that dissipates (A < 0) is
// limited only where its O(Δt²) part B would outweigh that (s ≥ −A/B). s is one number per step: the pair terms keep their antisymmetry, so linear momentum is
// still exchanged pairwise, and bodies receive s times the transfer's reaction.
#pragma once

#include "fluid/boundary_reactions.h"
#include "fluid/effects/micropolar_body_spin.h"
#include "fluid/effect.h"
#include "fluid/parallel.h"
#include "fluid/particle_store.h"

#include <algorithm>
#include <vector>

namespace swirl {

// How the transfer terms of eqs. (8)–(9) are applied (design note above).
enum class MicropolarMode {
    Bounded,  // scaled each step so that it never adds more energy than the last step's dissipation removed
    Paper,    // eqs. (8)–(9) as printed: a negative viscosity once ω follows ½ ∇×v
};

// The discrete ∇×ω of the linear transfer.
enum class MicropolarCurl {
    Symmetric,   // Price (2010), the paper's Section 4: pairwise antisymmetric, conserves linear momentum
    Difference,  // Σ V_j (ω_i − ω_j) × ∇W_ij (as the authors' library): exact for uniform ω at a free surface,
                 // but not pairwise antisymmetric (momentum is not conserved to round-off)
};

struct MicropolarSettings {
    double transferCoefficient = 0.1;  // ν_t, m²/s (paper: 0.05–0.3)
    double microinertia = 2.0;         // Θ, m² (paper: 2)
    double omegaSmoothing = 0.125;     // η, 1: XSPH coefficient for ω (paper: 0.125)
    double viscosity = 0.0;            // ν, m²/s: adds ν Δv and raises the transfer to ν + ν_t
    double rotationalViscosity = 0.0;  // ζ, m²/s
    Vec3d torque{0, 0, 0};             // τ, N m/m³: external torque density
    MicropolarMode mode = MicropolarMode::Bounded;
    MicropolarCurl curl = MicropolarCurl::Symmetric;
    bool wallsInCurl = true;           // wall samples (and no-slip ghosts) enter both curls
    bool onePass = true;               // the pair sums run in the DFSPH factors' pass, before the divergence solve
                                       // (StageHook::Factors); false: after it, in a pass of their own
    bool bodySpinExchange = false;     // moving bodies' samples enter the ω smoothing with their Ω, implicitly,
                                       // and receive the opposite torque (micropolar_body_spin.h); off by
                                       // default: at Θ = 2 m² it loads a paddle with ~100× its pressure torque
    double restitution = 0.5;          // β, 1: share of the last step's dissipation the bounded transfer may give back
};

// What the bounded mode did in the last step (zeros in paper mode).
struct MicropolarBudget {
    double scale = 1;        // s ∈ [0, 1] applied to the transfer
    double budget = 0;       // J (J/m in 2D): the energy the transfer was allowed to add
    double injected = 0;     // J: ΔE_t(s), what it added (≤ budget; negative when it dissipated)
    double unlimited = 0;    // J: ΔE_t(1), what the printed model would have added
    double fluidEnergy = 0;  // J: E of the fluid before the transfer
};

class Micropolar final : public Effect {
public:
    explicit Micropolar(const MicropolarSettings& s) : s_(s) {}
    std::string name() const override { return "micropolar"; }
    StageHook hooks() const override {
        const StageHook h = StageHook::Accelerations | StageHook::BeforePressure;
        return fusedWithFactors() ? h | StageHook::Factors : h;
    }
    void attach(Simulation& sim) override;
    double diffusivity() const override { return std::max(s_.viscosity, s_.rotationalViscosity / s_.microinertia); }
    // The linear transfer and the angular acceleration α of eq. (7) with the ω-XSPH rate, and the DFSPH
    // factors α_i: one neighbor loop, before the divergence solve. Paper mode adds the transfer to "a";
    // bounded mode keeps it apart until the step size is known.
    void computeFactors(Simulation& sim) override;
    // ν Δv, ζ Δω and τ/ρ, where set (after the divergence solve); the loop above too without one pass or
    // without a transfer.
    void addAccelerations(Simulation& sim) override;
    // Paper: ω += Δt α. Bounded: the scale s from the energy budget, then v += s Δt a_t, ω += Δt (s α_t + α_r).
    void beforePressure(Simulation& sim) override;

    const MicropolarSettings& settings() const { return s_; }
    const MicropolarBudget& lastBudget() const { return last_; }
    // The spin exchange's torque on each body in the last step, N m (N m/m in 2D); empty without bodies.
    const std::vector<Vec3d>& lastBodySpinTorques() const { return bodySpin_.lastTorques(); }
    // E = Σ m (½|v|² − g·x + ½ Θ |ω|²) of the fluid, J (J/m in 2D).
    double fluidEnergy(Simulation& sim) const;

    std::vector<double> saveState() const override;
    void restoreState(const std::vector<double>& state) override;

private:
    struct PairSums;
    struct Context;
    // Σ m (½|v|² − g·x + ½ Θ |ω|²) and the two coefficients of ΔE_t(s) = s A + s² B.
    struct EnergySums {
        double energy = 0, a = 0, b = 0;
        EnergySums& operator+=(const EnergySums& o) {
            energy += o.energy, a += o.a, b += o.b;
            return *this;
        }
    };
    template <bool Smoothing, MicropolarCurl Curl>
    PairSums fluidPairSums(const Context& c, std::size_t i) const;
    void boundaryPairSums(const Context& c, std::size_t i, PairSums& sums, BoundaryReactions* transferSink) const;
    void ghostPairSums(const Context& c, std::size_t i, PairSums& sums) const;
    Vec3 boundaryGradient(const Context& c, std::size_t i) const;
    bool fusedWithFactors() const;
    // The pair loop of computeFactors, writing the factors where `factor` is given.
    void pairPass(Simulation& sim, Real* factor);
    double transferScale(Simulation& sim);

    MicropolarSettings s_;
    Field<Vec3>* omega_ = nullptr;           // ω, 1/s
    Field<Vec3>* alpha_ = nullptr;           // scratch: Dω/Dt (bounded: without the transfer), 1/s²
    Field<Vec3>* transferLinear_ = nullptr;  // scratch, bounded only: a_t = ν_t ∇×ω, m/s²
    Field<Vec3>* transferAngular_ = nullptr; // scratch, bounded only: α_t = (ν_t/Θ)(∇×v − 2ω), 1/s²
    Field<Real>* inverseDensity_ = nullptr;  // scratch: 1/ρ, m³/kg, so the pair loop does not divide
    BoundaryReactions transferReactions_;    // bounded with bodies: the transfer's reactions before scaling
    MicropolarBodySpin bodySpin_;            // the ω smoothing at moving bodies, implicit, with their torque
    ChunkReducer<EnergySums> energyReducer_;
    ChunkReducer<PowerSums> powerReducer_;  // addAccelerations' powers for the energy accounting
    // Bounded-mode state carried from one step to the next (checkpointed).
    bool havePrevious_ = false;
    double previousEnergy_ = 0;    // J: E before the last transfer
    double previousInjected_ = 0;  // J: what the last transfer added
    double previousDt_ = 0;        // s
    double debt_ = 0;              // J ≤ 0: energy the numerics added that no budget has been denied yet
    MicropolarBudget last_;
};

}  // namespace swirl
