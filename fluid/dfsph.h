// Divergence-free SPH (Bender & Koschier 2017, "Divergence-Free SPH for Incompressible and Viscous
// Fluids", IEEE TVCG 23(3)), with a conjugate-gradient variant of its pressure solves.
//
// Design note. Everything is written in the density ratio ρ̃ = ρ/ρ0 and particle volumes V = m/ρ0, so
// the solver is independent of the density unit. The pressure acceleration in symmetric form is
//   a_i = −(M κ)_i,  (M κ)_i = Σ_j V (κ_i + κ_j) ∇W_ij + κ_i Σ_b ψ_b ∇W_ib,     κ = ρ0 p / ρ²  (m²/s²),
// with Akinci boundaries mirroring the fluid particle's own κ_i, and the rate of change of ρ̃ is
//   (D v)_i = Σ_j V (v_i − v_j)·∇W_ij + Σ_b ψ_b (v_i − v_b)·∇W_ib.
// A pressure κ applied over Δt changes the predicted ratio by −Δt² (D M κ)_i. D is the transpose of M
// (sum over pairs, ∇W_ij = −∇W_ji), so A = D M is symmetric positive semi-definite. Both solves reduce
// the per-particle error b_i (predicted compression ρ̃* − 1, or Δt · Dρ̃/Dt, clamped at 0 so a free
// surface is never pulled) by solving Δt² A κ = b:
//   - "jacobi" (the paper's Alg. 2/3): κ_i = b_i α_i / Δt² with the DFSPH factor
//       α_i = 1 / ( |Σ_j V ∇W_ij + Σ_b ψ_b ∇W_ib|² + Σ_j |V ∇W_ij|² )  ≈ 1 / A_ii   (m²),
//     repeated until the mean error is below tolerance. Each iteration is two neighbor passes.
//   - "cg": preconditioned conjugate gradients on the same system, restricted to the particles whose
//     predicted error is above −1 % (the others are free surface with κ = 0, as air cells are in a grid
//     solver; slightly expanded interior particles stay in with b = 0 so the pressure field has no holes),
//     with α as the Jacobi preconditioner. Inside the set the error is signed, so the solve also undoes
//     expansion (it stops on the mean |error|; see cg_stop_on_compression for the faster variant). Each iteration is the same two neighbor passes, but the error of
//     smooth, column-sized modes falls in O(√cond) instead of O(cond) iterations: a 50-particle-deep
//     column at Δt = 5 ms needs tens of Jacobi iterations per step and diverges when they are capped.
//     When the solve is done, particles that the new pressure compressed join the set and the solve
//     repeats (rarely more than once).
//   - "bounded_cg" (fluid/dfsph_bounded_cg.cpp): the same CG inside a primal-dual active-set loop, so that
//     κ ≥ 0 everywhere, as with Jacobi, and a free surface is never pulled: CG on the particles with κ > 0,
//     then κ < 0 projected to 0 and compressed particles at κ = 0 released, repeated until both hold.
//     1.07× CG's time per run on the 118k bench; no tension to clump spray into pairs.
// Rigid bodies (CG): a dynamic body's velocity responds to the pressure within the solve. For a
// direction p, the body receives F_k = Σ m p_i ψ_b ∇W_ib and its torque, its samples change velocity by
// Δt (F_k/M_k + (I_k⁻¹ τ_k) × r_b), and that enters the predicted divergence: A gains J M_b⁻¹ Jᵀ, still
// symmetric positive semi-definite. Without it a body pressed against a thin fluid film (a box settling
// on another) is an explicit stiff spring with a huge added mass and is kicked away.
// κ is kept in pressure units (not an impulse), so the warm start — a share of last step's total κ,
// applied first to the particles inside the fluid (current density within 1 % of ρ0 or above) — stays
// correct when Δt changes between steps.
#pragma once

#include "fluid/parallel.h"
#include "fluid/particle_store.h"
#include "fluid/settings.h"
#include "fluid/types.h"

#include <memory>
#include <vector>

namespace swirl {

class Simulation;
class BoundaryReactions;
struct StepReport;
struct DfsphPassData;  // the per-pass pointers and constants every DFSPH pass reads (dfsph_pass_data.h)

class DfsphSolver {
public:
    DfsphSolver();
    ~DfsphSolver();
    void attach(ParticleStore& fluid, PressureIteration iteration);
    // Rigid bodies are present: the CG solve treats them implicitly (registers its scratch field).
    void enableBodyCoupling(ParticleStore& fluid, const BoundaryReactions& bodies);
    // α_i from the current neighborhoods (Alg. 1, line 4 of the paper).
    void computeFactors(Simulation& sim);
    // Makes Dρ/Dt ≈ 0 with the current velocities (Alg. 2); uses the previous step's Δt.
    void solveDivergence(Simulation& sim, StepReport& report);
    // Makes the density after x += Δt v equal ρ0 (Alg. 3).
    void solveDensity(Simulation& sim, StepReport& report);

    // Adds to `reactions` this step's pressure force on every body boundary particle b: the opposite of
    // the impulse that both solves gave the fluid through b, m (Δt_div κ^v_i + Δt κ_i) ψ_b ∇W_ib, over
    // Δt. Call after solveDensity, before the positions move (∇W_ib is the solves' own).
    void addPressureReactions(Simulation& sim, BoundaryReactions& reactions) const;

    // The two neighbor passes of one CG iteration of either solve, q = Δt² D M p on the active set of the
    // last solve (M p goes to the solver's scratch), exactly as solveDensity/solveDivergence run them
    // without implicit bodies. For benchmarks and tests: the solves themselves need no caller for it.
    // Requires the CG iteration and a solve before it (the active set and scratch fields are its own).
    void applySystem(Simulation& sim, const Real* p, Real* q, double dt);

    Field<Real>& factor() { return *alpha_; }
    // α_i from its sums over i's neighbours, g = Σ_j V ∇W_ij + Σ_b ψ_b ∇W_ib and s = Σ_j |V ∇W_ij|² (m⁻¹, m⁻²).
    // An isolated particle has no gradient to push along: it gets no pressure (α = 0).
    static Real factorFromSums(const Vec3& g, Real s, Real V) {
        const Real denom = g.squaredNorm() + s;
        return denom > Real(1e-9) * V * V ? Real(1) / denom : Real(0);
    }
    // Δt the last divergence solve applied its κ over (s): the pressure reactions scale by it (checkpoints).
    double divergenceStep() const { return divergenceDt_; }
    // w = Δt_div / Δt when the divergence solve ran (0 without it, or before the first step): the stiffness both
    // solves applied over the step is k_i = κ_i + w κ^v_i (the pressure reactions, wall loads and probes use it).
    double divergenceImpulseWeight(const Simulation& sim) const;
    void setDivergenceStep(double dt) { divergenceDt_ = dt; }
    // Total κ of the last constant-density solve (m²/s²); pressure p = κ ρ² / ρ0.
    Field<Real>& densityStiffness() { return *kappa_; }

private:
    // v_i −= Δt (M κ)_i.
    void applyPressure(Simulation& sim, const Real* kappa, double dt);
    // Error pass for the divergence solve: fills error_ with the signed b_i = Δt Dρ̃/Dt and active_,
    // returns the mean of max(b_i, 0), the solve's error measure.
    double divergencePass(Simulation& sim, double dt, bool reuseResidual);
    // Error pass for the density solve: b_i = ρ̃_i + Δt (D v)_i − 1, of which the existing compression ρ̃_i − 1
    // counts only up to correctableCompression. With `reuseResidual`, active particles take their CG residual
    // instead of a neighbor loop.
    double densityPass(Simulation& sim, double dt, bool reuseResidual);
    // The existing compression one step of Δt may remove: d U_c Δt / 2r; infinite without U_c.
    static Real correctableCompression(const Simulation& sim, double dt);
    // Fluid particles (over all processes) compressed beyond it.
    static std::size_t countLimitedCompressions(Simulation& sim, double dt);
    // Warm start, then the chosen iteration until the mean error is below `tolerance` (after at least
    // minIterations) or maxIterations is reached. Returns the number of iterations after the warm start;
    // `fellBack` is set when a CG solve diverged and Jacobi finished it.
    // Particles with fewer than minNeighbors neighbours (fluid + boundary) take no pressure ("bounded_cg";
    // the passes leave them out of the others).
    // `warmStart`: the share of last step's κ applied first.
    template <class Pass>
    int solve(Simulation& sim, Field<Real>& total, double tolerance, int minIterations, int maxIterations, double dt,
              double warmStart, Index minNeighbors, Pass&& pass, double& error, bool& fellBack);
    static double divergenceWarmStart(const PressureSolverSettings& ps);
    static double densityWarmStart(const PressureSolverSettings& ps);
    template <class Pass>
    int solveJacobi(Simulation& sim, Field<Real>& total, double tolerance, int minIterations, int maxIterations,
                    double dt, Pass&& pass, double& error);
    template <class Pass>
    int solveConjugateGradient(Simulation& sim, Field<Real>& total, double tolerance, int minIterations,
                               int maxIterations, double dt, Pass&& pass, double& error, bool& fellBack);
    struct SumPair;
    // solveConjugateGradient's iterations on a fixed active set, from p = z with start = (Σ|r|, r·z), counted in
    // `it`: until the mean |r| meets `tolerance` (after minIterations) or `it` reaches maxIterations; true when the
    // residual diverged (the caller undoes the solve).
    bool iterateConjugateGradient(Simulation& sim, const DfsphPassData& d, bool implicitBodies, double tolerance,
                                  int minIterations, int maxIterations, double dt, SumPair start, int& it);
    // The CG's stopping measure of particle i's residual: |r_i|, or max(r_i, 0) with stop_on_compression_only; 0
    // outside the active set.
    double residualMeasure(bool compressionOnly, std::size_t i) const;
    static SumPair overProcesses(const Simulation& sim, SumPair s);  // both sums over the processes
    // "bounded_cg" (fluid/dfsph_bounded_cg.cpp): CG that keeps every κ ≥ 0, after the pass has filled b.
    // Particles with fewer than minNeighbors neighbours stay out. Returns the products it took; `diverged`
    // is set (and its velocity change undone) when the residual grew, for Jacobi to finish.
    int solveBoundedConjugateGradient(Simulation& sim, Field<Real>& total, double tolerance, int minIterations,
                                      int maxIterations, double dt, Index minNeighbors, double& error, bool& diverged);

    // Implicit rigid bodies (CG only): the velocity change u_k = m_k⁻¹ F_k(p), Ω_k = I_k⁻¹ τ_k(p) that a
    // pressure direction p gives each body, per unit Δt.
    void computeBodyResponse(Simulation& sim, const Real* p);
    // Σ_b ψ_b (u_k + Ω_k × r_b)·∇W_ib at fluid particle i, with the solve's pass data.
    Real bodyResponseDivergence(const DfsphPassData& d, std::size_t i) const;
    void markParticlesNearBodies(const DfsphPassData& d, std::size_t n);
    // Whether the CG solves treat the responding bodies implicitly this step (and marks who touches them).
    bool prepareImplicitBodies(Simulation& sim, const DfsphPassData& d);
    double applySystem(Simulation& sim, const DfsphPassData& d, bool implicitBodies, const Real* p, Vec3* mp, Real* q,
                       const std::uint8_t* active, Real dt2);
    BoundaryReactions* bodySink_ = nullptr;  // the coupling's bodies, for the responses (not owned)
    Field<std::uint8_t>* nearBody_ = nullptr;  // scratch: has a responsive body's sample as neighbor
    std::unique_ptr<BoundaryReactions> responseSink_;
    std::vector<Vec3d> bodyForce_, bodyMoment_, bodyLinear_, bodyAngular_;
    std::vector<double> bodySums_;  // bodyForce_ and bodyMoment_ packed for the sum over processes

    double divergenceDt_ = 0;           // Δt the last divergence solve applied its κ over, s
    Field<Real>* alpha_ = nullptr;      // α, m²
    Field<Real>* kappa_ = nullptr;      // κ of the density solve (warm start), m²/s²
    Field<Real>* kappaV_ = nullptr;     // κ of the divergence solve (warm start), m²/s²
    Field<Real>* kappaStep_ = nullptr;  // scratch: this iteration's κ (Jacobi) or the solve's κ (CG)
    Field<Real>* error_ = nullptr;      // scratch: b_i, then the CG residual
    Field<std::uint8_t>* active_ = nullptr;  // scratch: particle takes part in the CG system
    // A particle joins the CG system when its predicted error is above −1 %: slightly expanded interior
    // particles must carry pressure too (with b = 0, "stay as you are"), or the pressure field has holes
    // that the rest of the fluid squeezes; free-surface particles, several % below ρ0, stay out (κ = 0).
    static constexpr double kActiveMargin = 0.01;
    // A CG solve whose residual (mean |r|) grows past this factor of the smallest it reached has diverged
    // (solveConjugateGradient). It does not fire on the 118k micropolar bench (its state checksum is unchanged).
    static constexpr double kDivergenceGrowth = 4.0;
    // Two sums in one pass (the CG's |r| and r·z), each combined in chunk order like ChunkReducer<double>'s,
    // so fusing them changes no bit of the result.
    struct SumPair {
        double first = 0, second = 0;
        SumPair& operator+=(const SumPair& o) {
            first += o.first;
            second += o.second;
            return *this;
        }
    };
    ChunkReducer<SumPair> pairReducer_;
    // The sums of one sweep of the bounded CG (fluid/dfsph_bounded_cg.cpp), combined in chunk order.
    struct BoundedSums {
        double free = 0;        // Σ |r| (or max(r, 0)) over the free set F
        double atZero = 0;      // Σ max(r, 0) over the particles held at κ = 0
        double compressed = 0;  // Σ max(r, 0), the solve's reported error
        double rz = 0;          // Σ_F r z, for CG
        BoundedSums& operator+=(const BoundedSums& o) {
            free += o.free;
            atZero += o.atZero;
            compressed += o.compressed;
            rz += o.rz;
            return *this;
        }
    };
    struct BoundedCg;  // one bounded solve's state and stages
    ChunkReducer<BoundedSums> boundedReducer_;
    // CG and bounded CG only (registered when the scene chooses them):
    Field<Real>* direction_ = nullptr;  // scratch: search direction p
    Field<Real>* product_ = nullptr;    // scratch: Δt² A p
    Field<Vec3>* mp_ = nullptr;         // scratch: M p
};

}  // namespace swirl
