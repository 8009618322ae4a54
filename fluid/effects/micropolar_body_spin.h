// The spin exchange between the micropolar ω and rigid bodies: the ω-XSPH term of the paper's Section 5 at a
// body's samples, solved implicitly with the body, and handed to the body as a torque.
//
// Design note. The ω smoothing pulls a fluid particle's spin towards its neighbors' (η Σ V_j W_ij (ω_j − ω_i)
// per step); a body sample's "ω" is the body's angular velocity Ω. With spin inertia μ = Θ m per particle and
//     a_i = μ η Σ_{b ∈ body} ψ_b W_ib          (kg m², per particle and body)
// the explicit form gives the particle μ Δω_i = a_i (Ω − ω_i) and the body the opposite. The fluid around a
// body has a spin inertia Σ μ (Θ = 2 m² per kg) far above the body's I, so the explicit exchange is unstable
// (measured: a paddle's tank left its walls in 33 steps). Solved backward in time with the body instead,
//     μ (ω_i' − ω_i) = a_i (Ω' − ω_i'),   I (Ω' − Ω) = Σ_i a_i (ω_i' − Ω'),
// it has a closed form per body: with b_i = a_i μ / (μ + a_i),
//     (1 + B I⁻¹) Ω' = Ω + I⁻¹ S,   B = Σ b_i,   S = Σ b_i ω_i,
//     ω_i' = (μ ω_i + a_i Ω') / (μ + a_i),
// and the body receives τ = Σ_i a_i (ω_i' − Ω') / Δt, which Bullet turns into the same Ω' over the step. I⁻¹
// is the body's response (BoundaryReactions::responses): zero for kinematic bodies and motors below their limit,
// whose Ω the exchange cannot change (the motor supplies τ), the hinge axis only for a motor at its limit.
// Properties: Σ μ ω + (the body's spin) is exchanged exactly (the torque is computed from the fluid's final ω,
// so this holds to round-off whatever the solve), and the exchange only dissipates (a backward-Euler
// relaxation of ω and Ω towards each other). A particle next to two bodies is updated towards both at once,
// ω_i' = (μ ω_i + Σ a_ib Ω_b') / (μ + Σ a_ib); each body's Ω' then uses b_ib = a_ib μ / (μ + Σ a_ib) (exact
// for one body, a little less implicit for several), and the torques still balance exactly.
#pragma once

#include "fluid/types.h"

#include <cstdint>
#include <vector>

namespace swirl {

class BoundaryReactions;
class NeighborList;
class Simulation;

class MicropolarBodySpin {
public:
    // After the explicit ω update of the step: exchanges spin between `omega` and the moving bodies' samples
    // (η: the ω-XSPH coefficient, Θ: the microinertia, m²), updates `omega`, and adds each body's torque to the
    // simulation's boundary reactions. Needs the kernel values (Simulation::requestKernelValues).
    void apply(Simulation& sim, Vec3* omega, double eta, double theta);

    // The torque the last apply handed to body k, N m (N m/m in 2D).
    const std::vector<Vec3d>& lastTorques() const { return torque_; }

private:
    // Up to kMaxBodies bodies per particle: further bodies next to the same particle are left out of the
    // exchange (the same way in both passes, so what is exchanged still balances).
    static constexpr int kMaxBodies = 4;
    struct Touches {
        int count = 0;
        std::int32_t body[kMaxBodies];
        double a[kMaxBodies];  // a_ib, kg m²
        double total = 0;      // Σ_b a_ib
    };
    struct Samples {
        const NeighborList& neighbors;  // fluid → boundary, with kernel values
        const BoundaryReactions& reactions;
        const Real* psi;                // ψ_b, m³
        std::size_t movingBegin;        // samples of moving bodies from here on
        double muEta;                   // μ η, kg m²
    };
    static Touches touches(const Samples& s, std::size_t i);

    std::vector<double> weight_;      // [chunk][body]: Σ b_i
    std::vector<Vec3d> weighted_;     // [chunk][body]: Σ b_i ω_i
    std::vector<Vec3d> chunkTorque_;  // [chunk][body]: Σ a_i (ω_i' − Ω')
    std::vector<Vec3d> spin_;         // Ω per body, 1/s
    std::vector<Vec3d> newSpin_;      // Ω' per body, 1/s
    std::vector<Vec3d> torque_;       // per body, N m (this process's fluid when distributed)
    std::vector<double> sums_;        // per body B, S (4 values), summed over processes
};

}  // namespace swirl
