#include "fluid/dfsph.h"

#include "fluid/boundary_reactions.h"
#include "fluid/dfsph_pass_data.h"
#include "fluid/simulation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace swirl {

using dfsph_detail::divergenceMinNeighbors;
using dfsph_detail::divergencesTwoAtATime;
using dfsph_detail::multiplyDivergence;
using dfsph_detail::multiplyPressureGradient;
using dfsph_detail::subtractPressureGradient;
using dfsph_detail::undoVelocityChange;

DfsphSolver::DfsphSolver() = default;
DfsphSolver::~DfsphSolver() = default;

void DfsphSolver::computeBodyResponse(Simulation& sim, const Real* p) {
    BoundaryReactions& bodies = *bodySink_;
    const int nb = bodies.bodyCount();
    bodyForce_.assign(nb, Vec3d::Zero());
    bodyMoment_.assign(nb, Vec3d::Zero());
    const DfsphPassData d(sim);
    const double m = sim.particleMass();
    BoundaryReactions& sink = *responseSink_;
    sink.reset(sim.fluid().size());
    const std::uint8_t* near = nearBody_->data();
    forEachParticle(sim.ownedCount(), [&](std::size_t i) {
        if (!near[i] || p[i] == Real(0)) return;
        const Index* nbr = d.bn.begin(i);
        const Real* fb = d.bn.gradFactors(i);
        for (Index n = 0, c = d.bn.count(i); n < c; ++n) {
            const Index b = nbr[n];
            sink.add(i, b, d.xb[b], (m * double(p[i]) * double(d.psi[b] * fb[n])) * (d.x[i] - d.xb[b]).cast<double>());
        }
    });
    sink.accumulate(bodyForce_, bodyMoment_);
    // Every process's fluid pushes the bodies: the impulse is the sum over processes (one reduction per CG iteration).
    sim.sumOverProcesses(bodyForce_, bodyMoment_, bodySums_);
    const auto& resp = bodies.responses();
    for (int k = 0; k < nb; ++k) {
        const Vec3d torque = bodyMoment_[k] - resp[k].centre.cross(bodyForce_[k]);
        bodyLinear_[k] = resp[k].inverseMass * bodyForce_[k];
        bodyAngular_[k] = resp[k].inverseInertia * torque;
    }
}

Real DfsphSolver::bodyResponseDivergence(const DfsphPassData& d, std::size_t i) const {
    // Σ_b ψ_b (u_k + Ω_k × (x_b − c_k))·∇W_ib over the samples of responsive bodies.
    const BoundaryReactions& bodies = *bodySink_;
    const auto& resp = bodies.responses();
    const Index* nbr = d.bn.begin(i);
    const Real* fb = d.bn.gradFactors(i);
    double s = 0;
    for (Index n = 0, c = d.bn.count(i); n < c; ++n) {
        const Index b = nbr[n];
        const std::int32_t k = bodies.bodyOf(b);
        if (k == BoundaryReactions::kNoBody) continue;
        const Vec3d xbd = d.xb[b].cast<double>();
        const Vec3d u = bodyLinear_[k] + bodyAngular_[k].cross(xbd - resp[k].centre);
        s += double(d.psi[b] * fb[n]) * u.dot((d.x[i] - d.xb[b]).cast<double>());
    }
    return Real(s);
}

void DfsphSolver::enableBodyCoupling(ParticleStore& fluid, const BoundaryReactions& bodies) {
    if (!nearBody_) nearBody_ = &fluid.addScratch<std::uint8_t>("dfsph.near_body", std::uint8_t(0));
    responseSink_ = std::make_unique<BoundaryReactions>();
    responseSink_->configure(bodies.bodies(), bodies.bodyCount());
    const std::size_t nb = std::size_t(bodies.bodyCount());
    bodyForce_.assign(nb, Vec3d::Zero());
    bodyMoment_.assign(nb, Vec3d::Zero());
    bodyLinear_.assign(nb, Vec3d::Zero());
    bodyAngular_.assign(nb, Vec3d::Zero());
}

void DfsphSolver::attach(ParticleStore& fluid, PressureIteration iteration) {
    alpha_ = &fluid.add<Real>("dfsph.alpha", Real(0));
    kappa_ = &fluid.add<Real>("dfsph.kappa", Real(0));
    kappaV_ = &fluid.add<Real>("dfsph.kappa_v", Real(0));
    kappaStep_ = &fluid.addScratch<Real>("dfsph.kappa_step", Real(0));
    error_ = &fluid.addScratch<Real>("dfsph.error", Real(0));
    active_ = &fluid.addScratch<std::uint8_t>("dfsph.active", std::uint8_t(0));
    if (iteration != PressureIteration::Jacobi) {
        direction_ = &fluid.addScratch<Real>("dfsph.cg_direction", Real(0));
        product_ = &fluid.addScratch<Real>("dfsph.cg_product", Real(0));
        mp_ = &fluid.addScratch<Vec3>("dfsph.cg_mp", Vec3::Zero());
    }
}

// α_i from the sums of particle i's fluid pairs (g: Σ V ∇W_ij, s: Σ |V ∇W_ij|²) and its boundary pairs.
static Real factorOf(const DfsphPassData& d, std::size_t i, Vec3 g, Real s) {
    const Vec3 xi = d.x[i];
    const Index* nb = d.bn.begin(i);
    const Real* fb = d.bn.gradFactors(i);
    for (Index n = 0, c = d.bn.count(i); n < c; ++n) g += (d.psi[nb[n]] * fb[n]) * (xi - d.xb[nb[n]]);
    return DfsphSolver::factorFromSums(g, s, d.V);
}

// Two particles' fluid sums side by side: each in its own list order, so bit-identical to one at a time, while
// the two dependent chains overlap (see DfsphPassData::pressureGradient2).
void DfsphSolver::computeFactors(Simulation& sim) {
    const DfsphPassData d(sim);
    Real* alpha = alpha_->data();
    // Particle i's fluid sums from its pair `from` on.
    const auto fluidSums = [&](std::size_t i, Index from, Vec3& g, Real& s) {
        const Vec3 xi = d.x[i];
        const Index* nj = d.fn.begin(i);
        const Real* fj = d.fn.gradFactors(i);
        for (Index n = from, c = d.fn.count(i); n < c; ++n) {
            const Vec3 gj = (d.V * fj[n]) * (xi - d.x[nj[n]]);
            g += gj;
            s += gj.squaredNorm();
        }
    };
    forEachChunk(sim.ownedCount(), [&](std::size_t b, std::size_t e) {
        std::size_t i = b;
        for (; i + 1 < e; i += 2) {
            const std::size_t i0 = i, i1 = i + 1;
            const Vec3 x0 = d.x[i0], x1 = d.x[i1];
            const Index *nj0 = d.fn.begin(i0), *nj1 = d.fn.begin(i1);
            const Real *fj0 = d.fn.gradFactors(i0), *fj1 = d.fn.gradFactors(i1);
            Vec3 g0 = Vec3::Zero(), g1 = Vec3::Zero();
            Real s0 = 0, s1 = 0;
            Index n = 0;
            for (const Index c = std::min(d.fn.count(i0), d.fn.count(i1)); n < c; ++n) {
                const Vec3 gj0 = (d.V * fj0[n]) * (x0 - d.x[nj0[n]]);
                const Vec3 gj1 = (d.V * fj1[n]) * (x1 - d.x[nj1[n]]);
                g0 += gj0;
                s0 += gj0.squaredNorm();
                g1 += gj1;
                s1 += gj1.squaredNorm();
            }
            fluidSums(i0, n, g0, s0);
            fluidSums(i1, n, g1, s1);
            alpha[i0] = factorOf(d, i0, g0, s0);
            alpha[i1] = factorOf(d, i1, g1, s1);
        }
        if (i < e) {
            Vec3 g = Vec3::Zero();
            Real s = 0;
            fluidSums(i, 0, g, s);
            alpha[i] = factorOf(d, i, g, s);
        }
    });
}

void DfsphSolver::applySystem(Simulation& sim, const Real* p, Real* q, double dt) {
    if (!mp_) throw std::logic_error("DfsphSolver::applySystem needs the CG iteration");
    const DfsphPassData d(sim);
    const std::size_t n = sim.ownedCount();
    Vec3* mp = mp_->data();
    const std::uint8_t* active = active_->data();
    const Real dt2 = Real(dt * dt);
    sim.refreshHalo(const_cast<Real*>(p));
    multiplyPressureGradient(d, n, p, mp);
    sim.refreshHalo(mp);
    multiplyDivergence(d, n, mp, active, dt2, q);
}

void DfsphSolver::applyPressure(Simulation& sim, const Real* k, double dtD) {
    sim.refreshHalo(const_cast<Real*>(k));  // the gradient reads κ_j
    const DfsphPassData d(sim);
    subtractPressureGradient(d, sim.ownedCount(), k, Real(dtD), d.v);
}

double DfsphSolver::divergencePass(Simulation& sim, double dt, bool reuseResidual) {
    const DfsphPassData d(sim);
    sim.refreshHalo(d.v);  // the divergence reads v_j
    Real* b = error_->data();
    std::uint8_t* active = active_->data();
    const Real dtR = Real(dt);
    const Index minNeighbors = divergenceMinNeighbors(sim);
    const std::size_t n = sim.ownedCount();
    const auto enough = [&](std::size_t i) { return d.fn.count(i) + d.bn.count(i) >= minNeighbors; };
    const double sum = sim.sumOverProcesses(sim.reducer().sumChunks(n, [&](std::size_t begin, std::size_t end) {
        const auto fresh = [&](std::size_t i) { return !(reuseResidual && active[i]) && enough(i); };
        divergencesTwoAtATime(d, begin, end, fresh, d.v, d.vb, b);
        double s = 0;
        for (std::size_t i = begin; i < end; ++i) {
            Real e = 0;
            if (reuseResidual && active[i])
                e = b[i];  // the CG residual is this particle's predicted error (linear in v)
            else if (enough(i))
                e = dtR * b[i];
            active[i] = enough(i) && e > -Real(kActiveMargin);
            b[i] = e;
            s += double(std::max(Real(0), e));
        }
        return s;
    }));
    const double total = sim.totalFluidCount();
    return total > 0 ? sum / total : 0.0;
}

// The part of a particle's existing compression ρ_i/ρ0 − 1 one step may remove: d U_c Δt / 2r
// (PressureSolverSettings::compressionCorrectionSpeed), unlimited without U_c.
Real DfsphSolver::correctableCompression(const Simulation& sim, double dt) {
    const double speed = sim.settings().pressure.compressionCorrectionSpeed;
    if (!(speed > 0)) return std::numeric_limits<Real>::infinity();
    return Real(sim.dimension() * speed * dt / sim.settings().spacing());
}

double DfsphSolver::densityPass(Simulation& sim, double dt, bool reuseResidual) {
    const DfsphPassData d(sim);
    sim.refreshHalo(d.v);  // the divergence reads v_j
    const Real* rho = sim.fluid().get<Real>("density").data();
    const Real invRho0 = Real(1) / sim.restDensity();
    Real* b = error_->data();
    std::uint8_t* active = active_->data();
    const Real dtR = Real(dt);
    const Real correctable = correctableCompression(sim, dt);
    const std::size_t n = sim.ownedCount();
    const double sum = sim.sumOverProcesses(sim.reducer().sumChunks(n, [&](std::size_t begin, std::size_t end) {
        const auto fresh = [&](std::size_t i) { return !(reuseResidual && active[i]); };
        divergencesTwoAtATime(d, begin, end, fresh, d.v, d.vb, b);
        double s = 0;
        for (std::size_t i = begin; i < end; ++i) {
            Real e;
            if (reuseResidual && active[i]) {
                e = b[i];
            } else {
                // Δt (D v)_i as a product of its own, so that FMA contraction fuses it into the sum below; fusing
                // ρ_i/ρ0 there instead would round otherwise (docs/performance.md).
                const Real change = dtR * b[i];
                e = rho[i] * invRho0 + change - Real(1);
                // What is beyond this step's share is left for the next steps (the same bits when nothing is).
                const Real excess = rho[i] * invRho0 - Real(1) - correctable;
                if (excess > 0) e -= excess;
            }
            active[i] = e > -Real(kActiveMargin);
            b[i] = e;
            // Only compression counts: a free surface is allowed to be less dense (no tension).
            s += double(std::max(Real(0), e));
        }
        return s;
    }));
    const double total = sim.totalFluidCount();
    return total > 0 ? sum / total : 0.0;
}

std::size_t DfsphSolver::countLimitedCompressions(Simulation& sim, double dt) {
    const Real correctable = correctableCompression(sim, dt);
    if (!std::isfinite(correctable)) return 0;
    const Real* rho = sim.fluid().get<Real>("density").data();
    const Real invRho0 = Real(1) / sim.restDensity();
    const double count = sim.reducer().sum(sim.ownedCount(), [&](std::size_t i) {
        return rho[i] * invRho0 - Real(1) > correctable ? 1.0 : 0.0;
    });
    return std::size_t(sim.sumOverProcesses(count));
}

template <class Pass>
int DfsphSolver::solve(Simulation& sim, Field<Real>& total, double tolerance, int minIterations, int maxIterations,
                       double dt, double warmStart, Index minNeighbors, Pass&& pass, double& error, bool& fellBack) {
    const std::size_t n = sim.ownedCount();
    Real* kt = total.data();
    Real* ks = kappaStep_->data();

    if (warmStart > 0) {
        // Warm start only inside the fluid (density within 1 % of ρ0 or above): last step's pressure on
        // a particle that is now at the free surface would only spray it off.
        const Real* rho = sim.fluid().get<Real>("density").data();
        const Real threshold = Real((1 - kActiveMargin) * sim.restDensity());
        const Real w = Real(warmStart);
        forEachParticle(n, [&](std::size_t i) {
            ks[i] = rho[i] >= threshold ? w * kt[i] : Real(0);
            kt[i] = ks[i];
        });
        applyPressure(sim, ks, dt);
    } else {
        forEachParticle(n, [&](std::size_t i) { kt[i] = 0; });
    }
    switch (sim.settings().pressure.iteration) {
        case PressureIteration::ConjugateGradient:
            return solveConjugateGradient(sim, total, tolerance, minIterations, maxIterations, dt, pass, error, fellBack);
        case PressureIteration::BoundedConjugateGradient: {
            error = pass(false);
            const int it = solveBoundedConjugateGradient(sim, total, tolerance, minIterations, maxIterations, dt,
                                                         minNeighbors, error, fellBack);
            if (!fellBack) return it;
            return it + solveJacobi(sim, total, tolerance, minIterations, std::max(0, maxIterations - it), dt, pass, error);
        }
        case PressureIteration::Jacobi:
            break;
    }
    return solveJacobi(sim, total, tolerance, minIterations, maxIterations, dt, pass, error);
}

template <class Pass>
int DfsphSolver::solveJacobi(Simulation& sim, Field<Real>& total, double tolerance, int minIterations,
                             int maxIterations, double dt, Pass&& pass, double& error) {
    const std::size_t n = sim.ownedCount();
    Real* kt = total.data();
    Real* ks = kappaStep_->data();
    const Real* b = error_->data();
    const Real* alpha = alpha_->data();
    const Real invDt2 = Real(1.0 / (dt * dt));
    error = pass(false);
    int it = 0;
    while ((error > tolerance || it < minIterations) && it < maxIterations) {
        forEachParticle(n, [&](std::size_t i) {
            ks[i] = std::max(Real(0), b[i]) * alpha[i] * invDt2;
            kt[i] += ks[i];
        });
        applyPressure(sim, ks, dt);
        error = pass(false);
        ++it;
    }
    return it;
}

// Which particles touch a body that responds (walls and fixed bodies are skipped in the loops).
void DfsphSolver::markParticlesNearBodies(const DfsphPassData& d, std::size_t n) {
    std::uint8_t* near = nearBody_->data();
    const auto& resp = bodySink_->responses();
    forEachParticle(n, [&](std::size_t i) {
        std::uint8_t touches = 0;
        const Index* nbr = d.bn.begin(i);
        for (Index k = 0, c = d.bn.count(i); k < c && !touches; ++k) {
            const std::int32_t body = bodySink_->bodyOf(nbr[k]);
            touches = body != BoundaryReactions::kNoBody && resp[body].responds();
        }
        near[i] = touches;
    });
}

// q = Δt² D M p on the active set (with the responding bodies' velocity change when implicit); M p is kept in
// mp, it is the velocity change of this direction. Returns p·q.
double DfsphSolver::applySystem(Simulation& sim, const DfsphPassData& d, bool implicitBodies, const Real* p, Vec3* mp,
                                Real* q, const std::uint8_t* active, Real dt2) {
    const std::size_t n = sim.ownedCount();
    sim.refreshHalo(const_cast<Real*>(p));  // M p reads p_j
    multiplyPressureGradient(d, n, p, mp);
    sim.refreshHalo(mp);  // D (M p) reads (M p)_j
    if (!implicitBodies) {
        multiplyDivergence(d, n, mp, active, dt2, q);
        return sim.sumOverProcesses(sim.reducer().sum(n, [&](std::size_t i) { return double(p[i]) * double(q[i]); }));
    }
    computeBodyResponse(sim, p);
    const std::uint8_t* near = nearBody_->data();
    return sim.sumOverProcesses(sim.reducer().sum(n, [&](std::size_t i) {
        if (!active[i]) {
            q[i] = 0;
            return double(p[i]) * double(q[i]);
        }
        Real div = d.divergence(i, mp, nullptr);
        if (near[i]) div += bodyResponseDivergence(d, i);
        q[i] = dt2 * div;
        return double(p[i]) * double(q[i]);
    }));
}

DfsphSolver::SumPair DfsphSolver::overProcesses(const Simulation& sim, SumPair s) {
    double v[2] = {s.first, s.second};
    sim.sumOverProcesses(v, 2);
    return SumPair{v[0], v[1]};
}

// The residual is the remaining predicted error of each active particle (the prediction is linear in v). By
// default the solve stops on its mean magnitude, so expansion inside the fluid is corrected too; stopping on the
// compressed part alone (what DFSPH reports) saves ~18 % of the iterations on the bench scene but lets a confined
// swirl gain 13 % energy instead of 1.6 % (tests/unit/micropolar_test.cpp, measured).
double DfsphSolver::residualMeasure(bool compressionOnly, std::size_t i) const {
    const Real r = error_->data()[i];
    if (!active_->data()[i]) return 0.0;
    return double(compressionOnly ? std::max(Real(0), r) : std::abs(r));
}

template <class Pass>
int DfsphSolver::solveConjugateGradient(Simulation& sim, Field<Real>& total, double tolerance, int minIterations,
                                        int maxIterations, double dt, Pass&& pass, double& error, bool& fellBack) {
    const std::size_t n = sim.ownedCount();
    const DfsphPassData d(sim);
    Real* kt = total.data();
    Real* xk = kappaStep_->data();  // the κ this solve adds
    Real* r = error_->data();       // b, then the residual
    Real* p = direction_->data();
    const std::uint8_t* active = active_->data();
    const Real* alpha = alpha_->data();
    const Real precond = Real(1.0 / (dt * dt));  // z = α r / Δt² ≈ (Δt² A_ii)⁻¹ r
    const bool implicitBodies = prepareImplicitBodies(sim, d);
    const bool compressionOnly = sim.settings().pressure.stopOnCompressionOnly;

    error = pass(false);
    int it = 0;
    // Outer loop: the active set is fixed during one CG solve; particles that the new pressure
    // compresses join it for the next (pass(true) re-evaluates only the inactive ones).
    for (int outer = 0; outer < 4 && (error > tolerance || it < minIterations) && it < maxIterations; ++outer) {
        const SumPair start = overProcesses(sim, pairReducer_.sum(n, [&](std::size_t i) {
            xk[i] = 0;
            if (!active[i]) r[i] = 0;
            p[i] = alpha[i] * precond * r[i];
            return SumPair{residualMeasure(compressionOnly, i), double(r[i]) * double(p[i])};
        }));
        if (!(start.second > 0)) break;
        if (iterateConjugateGradient(sim, d, implicitBodies, tolerance, minIterations, maxIterations, dt, start, it)) {
            undoVelocityChange(sim, d, xk, Real(dt));
            fellBack = true;
            return it + solveJacobi(sim, total, tolerance, minIterations, std::max(0, maxIterations - it), dt, pass, error);
        }
        forEachParticle(n, [&](std::size_t i) { kt[i] += xk[i]; });
        error = pass(true);  // the true predicted error, including particles the new pressure compressed
    }
    return it;
}

// Divergence guard. A = D M = Mᵀ M is only semi-definite: the symmetric gradient has near-null modes (a constant
// κ in the interior, a checkerboard on a lattice) that a free surface pins at κ = 0. In a box full of fluid
// nothing pins them, and float CG can climb along them (measured: a 25 × 25 cavity at rest, mean |r| from 2.7e-4
// to 1.8e-2 in 40 iterations, the fluid at 157 m/s after one step). When the residual grows past
// kDivergenceGrowth × the best it reached, this returns true; the caller undoes the solve (v += Δt M x, exact up
// to round-off: the velocity change is linear in x) and Jacobi, which clamps κ ≥ 0 and cannot climb, finishes it.
bool DfsphSolver::iterateConjugateGradient(Simulation& sim, const DfsphPassData& d, bool implicitBodies, double tolerance,
                                           int minIterations, int maxIterations, double dt, SumPair start, int& it) {
    const std::size_t n = sim.ownedCount();
    Real* xk = kappaStep_->data();
    Real* r = error_->data();
    Real* p = direction_->data();
    Real* q = product_->data();
    Vec3* mp = mp_->data();
    const std::uint8_t* active = active_->data();
    const Real* alpha = alpha_->data();
    const double dt2 = dt * dt;
    const Real precond = Real(1.0 / dt2), dtR = Real(dt);
    const bool compressionOnly = sim.settings().pressure.stopOnCompressionOnly;
    double rz = start.second, bestResidual = start.first;
    while (it < maxIterations) {
        // q = Δt² D M p on the active set; M p is kept, it is the velocity change of this direction. r·z is summed
        // in the sweep that updates r (one sweep fewer; the same sums in the same chunk order, so the same bits).
        const double pq = applySystem(sim, d, implicitBodies, p, mp, q, active, Real(dt2));
        if (!(pq > 0)) break;
        const Real a = Real(rz / pq);
        const SumPair sums = overProcesses(sim, pairReducer_.sum(n, [&](std::size_t i) {
            d.v[i] -= (dtR * a) * mp[i];
            if (active[i]) {
                xk[i] += a * p[i];
                r[i] -= a * q[i];
            }
            const double ri = double(r[i]);  // 0 outside the active set
            return SumPair{residualMeasure(compressionOnly, i), ri * alpha[i] * precond * ri};
        }));
        const double resid = sums.first;
        ++it;
        if (resid / sim.totalFluidCount() <= tolerance && it >= minIterations) break;
        if (resid > kDivergenceGrowth * bestResidual) return true;
        bestResidual = std::min(bestResidual, resid);
        const double rzNew = sums.second;
        const Real beta = Real(rzNew / rz);
        rz = rzNew;
        forEachParticle(n, [&](std::size_t i) {
            if (active[i]) p[i] = alpha[i] * precond * r[i] + beta * p[i];
        });
    }
    return false;
}

// The bounded solve's divergence pass starts from zero: last step's κ_v, where the flow now expands, would be
// taken back by a projection nearly every step (a fifth of the 118k bench's particles), one product more than
// the one iteration the solve usually needs. Its density solve starts from a larger share than CG's, since what
// the surface no longer needs is projected away instead of pulling (docs/performance.md, "bounded_cg").
double DfsphSolver::divergenceWarmStart(const PressureSolverSettings& ps) {
    return ps.iteration == PressureIteration::BoundedConjugateGradient ? 0.0 : ps.divergenceWarmStartFactor;
}
double DfsphSolver::densityWarmStart(const PressureSolverSettings& ps) {
    return ps.iteration == PressureIteration::BoundedConjugateGradient ? ps.boundedWarmStartFactor : ps.warmStartFactor;
}

void DfsphSolver::solveDivergence(Simulation& sim, StepReport& report) {
    const auto& ps = sim.settings().pressure;
    const double dt = sim.dt();
    divergenceDt_ = dt;
    const double tolerance = ps.maxDivergenceErrorPercent * 0.01;
    double error = 0;
    report.divergenceFellBack = false;
    report.divergenceIterations =
        solve(sim, *kappaV_, tolerance, ps.minDivergenceIterations, ps.maxDivergenceIterations, dt,
              divergenceWarmStart(ps), divergenceMinNeighbors(sim),
              [&](bool reuse) { return divergencePass(sim, dt, reuse); }, error,
              report.divergenceFellBack);
    report.divergenceErrorPercent = error * 100.0;
    report.divergenceCapped = error > tolerance;
}

void DfsphSolver::solveDensity(Simulation& sim, StepReport& report) {
    const auto& ps = sim.settings().pressure;
    const double dt = sim.dt();
    const double tolerance = ps.maxDensityErrorPercent * 0.01;
    double error = 0;
    report.pressureFellBack = false;
    report.limitedCompressions = countLimitedCompressions(sim, dt);
    report.pressureIterations = solve(sim, *kappa_, tolerance, ps.minIterations, ps.maxIterations, dt,
                                      densityWarmStart(ps), Index(0),
                                      [&](bool reuse) { return densityPass(sim, dt, reuse); }, error,
                                      report.pressureFellBack);
    report.densityErrorPercent = error * 100.0;
    report.pressureCapped = error > tolerance;
}

double DfsphSolver::divergenceImpulseWeight(const Simulation& sim) const {
    return sim.settings().pressure.divergenceSolve && sim.dt() > 0 ? divergenceDt_ / sim.dt() : 0.0;
}

void DfsphSolver::addPressureReactions(Simulation& sim, BoundaryReactions& reactions) const {
    const DfsphPassData d(sim);
    const Real* kd = kappa_->data();
    const Real* kv = kappaV_->data();
    const double wv = divergenceImpulseWeight(sim);  // the divergence impulse, as a force over this Δt
    const double m = sim.particleMass();
    forEachParticle(sim.ownedCount(), [&](std::size_t i) {
        const double k = double(kd[i]) + wv * double(kv[i]);
        if (k == 0.0) return;
        const Vec3 xi = d.x[i];
        const Index* nb = d.bn.begin(i);
        const Real* fb = d.bn.gradFactors(i);
        for (Index n = 0, c = d.bn.count(i); n < c; ++n) {
            const Index b = nb[n];
            const Vec3 grad = fb[n] * (xi - d.xb[b]);  // ∇W_ib
            reactions.add(i, b, d.xb[b], (m * k * double(d.psi[b])) * grad.cast<double>());
        }
    });
}

}  // namespace swirl
