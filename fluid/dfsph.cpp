#include "fluid/dfsph.h"

#include "fluid/simulation.h"

#include <algorithm>
#include <cmath>

namespace swirl {

void DfsphSolver::attach(ParticleStore& fluid, PressureIteration iteration) {
    alpha_ = &fluid.add<Real>("dfsph.alpha", Real(0));
    kappa_ = &fluid.add<Real>("dfsph.kappa", Real(0));
    kappaV_ = &fluid.add<Real>("dfsph.kappa_v", Real(0));
    kappaStep_ = &fluid.addScratch<Real>("dfsph.kappa_step", Real(0));
    error_ = &fluid.addScratch<Real>("dfsph.error", Real(0));
    active_ = &fluid.addScratch<std::uint8_t>("dfsph.active", std::uint8_t(0));
    if (iteration == PressureIteration::ConjugateGradient) {
        direction_ = &fluid.addScratch<Real>("dfsph.cg_direction", Real(0));
        product_ = &fluid.addScratch<Real>("dfsph.cg_product", Real(0));
        mp_ = &fluid.addScratch<Vec3>("dfsph.cg_mp", Vec3::Zero());
    }
}

void DfsphSolver::computeFactors(Simulation& sim) {
    const auto& fn = sim.fluidNeighbors();
    const auto& bn = sim.boundaryNeighbors();
    const auto& kernel = sim.kernel();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const Real V = sim.particleVolume();
    Real* alpha = alpha_->data();
    forEachParticle(sim.fluid().size(), [&](std::size_t i) {
        const Vec3 xi = x[i];
        Vec3 g = Vec3::Zero();
        Real s = 0;
        for (const Index* j = fn.begin(i); j != fn.end(i); ++j) {
            const Vec3 gj = V * kernel.gradW(xi - x[*j]);
            g += gj;
            s += gj.squaredNorm();
        }
        for (const Index* b = bn.begin(i); b != bn.end(i); ++b) g += psi[*b] * kernel.gradW(xi - xb[*b]);
        const Real denom = g.squaredNorm() + s;
        // An isolated particle has no gradient to push along: it gets no pressure.
        alpha[i] = denom > Real(1e-9) * V * V ? Real(1) / denom : Real(0);
    });
}

void DfsphSolver::applyM(Simulation& sim, const Real* k, Vec3* u) {
    const auto& fn = sim.fluidNeighbors();
    const auto& bn = sim.boundaryNeighbors();
    const auto& kernel = sim.kernel();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const Real V = sim.particleVolume();
    forEachParticle(sim.fluid().size(), [&](std::size_t i) {
        const Vec3 xi = x[i];
        const Real ki = k[i];
        Vec3 a = Vec3::Zero();
        for (const Index* j = fn.begin(i); j != fn.end(i); ++j) {
            const Real kij = ki + k[*j];
            if (kij != Real(0)) a += kij * kernel.gradW(xi - x[*j]);
        }
        a *= V;
        if (ki != Real(0)) {
            Vec3 gb = Vec3::Zero();
            for (const Index* b = bn.begin(i); b != bn.end(i); ++b) gb += psi[*b] * kernel.gradW(xi - xb[*b]);
            a += ki * gb;
        }
        u[i] = a;
    });
}

void DfsphSolver::applyPressure(Simulation& sim, const Real* k, double dtD) {
    const auto& fn = sim.fluidNeighbors();
    const auto& bn = sim.boundaryNeighbors();
    const auto& kernel = sim.kernel();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const Real V = sim.particleVolume();
    const Real dt = Real(dtD);
    forEachParticle(sim.fluid().size(), [&](std::size_t i) {
        const Vec3 xi = x[i];
        const Real ki = k[i];
        Vec3 a = Vec3::Zero();
        for (const Index* j = fn.begin(i); j != fn.end(i); ++j) {
            const Real kij = ki + k[*j];
            if (kij != Real(0)) a += kij * kernel.gradW(xi - x[*j]);
        }
        a *= V;
        if (ki != Real(0)) {
            Vec3 gb = Vec3::Zero();
            for (const Index* b = bn.begin(i); b != bn.end(i); ++b) gb += psi[*b] * kernel.gradW(xi - xb[*b]);
            a += ki * gb;
        }
        v[i] -= dt * a;
    });
}

namespace {
// (D v)_i = Σ_j V (v_i − v_j)·∇W_ij + Σ_b ψ_b (v_i − v_b)·∇W_ib: the rate of change of ρ̃_i (1/s).
inline Real densityRate(std::size_t i, const Vec3* x, const Vec3* v, const Vec3* xb, const Vec3* vb,
                        const Real* psi, Real V, const NeighborList& fn, const NeighborList& bn,
                        const CubicSplineKernel& kernel) {
    const Vec3 xi = x[i], vi = v[i];
    Real rate = 0;
    for (const Index* j = fn.begin(i); j != fn.end(i); ++j) rate += (vi - v[*j]).dot(kernel.gradW(xi - x[*j]));
    rate *= V;
    for (const Index* b = bn.begin(i); b != bn.end(i); ++b)
        rate += psi[*b] * (vi - vb[*b]).dot(kernel.gradW(xi - xb[*b]));
    return rate;
}
}  // namespace

double DfsphSolver::divergencePass(Simulation& sim, double dt) {
    const auto& fn = sim.fluidNeighbors();
    const auto& bn = sim.boundaryNeighbors();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    const Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    const Vec3* vb = sim.boundary().get<Vec3>("v").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const Real V = sim.particleVolume();
    Real* b = error_->data();
    std::uint8_t* active = active_->data();
    const Real dtR = Real(dt);
    const Index minNeighbors = Index(sim.dimension() == 2 ? sim.settings().pressure.minNeighborsDivergence2d
                                                          : sim.settings().pressure.minNeighborsDivergence3d);
    const std::size_t n = sim.fluid().size();
    const double sum = sim.reducer().sum(n, [&](std::size_t i) {
        Real e = 0;
        bool enough = fn.count(i) + bn.count(i) >= minNeighbors;
        if (enough) e = dtR * densityRate(i, x, v, xb, vb, psi, V, fn, bn, sim.kernel());
        active[i] = enough && e > -Real(kActiveMargin);
        b[i] = e;
        return double(std::max(Real(0), e));
    });
    return n ? sum / double(n) : 0.0;
}

double DfsphSolver::densityPass(Simulation& sim, double dt) {
    const auto& fn = sim.fluidNeighbors();
    const auto& bn = sim.boundaryNeighbors();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    const Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    const Vec3* vb = sim.boundary().get<Vec3>("v").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const Real* rho = sim.fluid().get<Real>("density").data();
    const Real V = sim.particleVolume();
    const Real invRho0 = Real(1) / sim.restDensity();
    Real* b = error_->data();
    std::uint8_t* active = active_->data();
    const Real dtR = Real(dt);
    const std::size_t n = sim.fluid().size();
    const double sum = sim.reducer().sum(n, [&](std::size_t i) {
        const Real predicted = rho[i] * invRho0 + dtR * densityRate(i, x, v, xb, vb, psi, V, fn, bn, sim.kernel());
        // Only compression is corrected: a free surface is allowed to be less dense (no tension).
        active[i] = predicted > Real(1 - kActiveMargin);
        b[i] = predicted - Real(1);
        return double(std::max(Real(0), predicted - Real(1)));
    });
    return n ? sum / double(n) : 0.0;
}

template <class Pass>
int DfsphSolver::solve(Simulation& sim, Field<Real>& total, double tolerance, int minIterations, int maxIterations,
                       double dt, Pass&& pass, double& error) {
    const std::size_t n = sim.fluid().size();
    Real* kt = total.data();
    Real* ks = kappaStep_->data();
    const double warmStart = sim.settings().pressure.warmStartFactor;
    if (warmStart > 0) {
        // Warm start only where the fluid is predicted to be compressed: last step's pressure on a
        // particle that is now at the free surface would only spray it off.
        pass();
        const Real* b = error_->data();
        const Real w = Real(warmStart);
        forEachParticle(n, [&](std::size_t i) {
            ks[i] = b[i] > Real(0) ? w * kt[i] : Real(0);  // b: signed error of pass A
            kt[i] = ks[i];
        });
        applyPressure(sim, ks, dt);
    } else {
        forEachParticle(n, [&](std::size_t i) { kt[i] = 0; });
    }
    if (sim.settings().pressure.iteration == PressureIteration::ConjugateGradient)
        return solveConjugateGradient(sim, total, tolerance, minIterations, maxIterations, dt, pass, error);
    return solveJacobi(sim, total, tolerance, minIterations, maxIterations, dt, pass, error);
}

template <class Pass>
int DfsphSolver::solveJacobi(Simulation& sim, Field<Real>& total, double tolerance, int minIterations,
                             int maxIterations, double dt, Pass&& pass, double& error) {
    const std::size_t n = sim.fluid().size();
    Real* kt = total.data();
    Real* ks = kappaStep_->data();
    const Real* b = error_->data();
    const Real* alpha = alpha_->data();
    const Real invDt2 = Real(1.0 / (dt * dt));
    error = pass();
    int it = 0;
    while ((error > tolerance || it < minIterations) && it < maxIterations) {
        forEachParticle(n, [&](std::size_t i) {
            ks[i] = std::max(Real(0), b[i]) * alpha[i] * invDt2;
            kt[i] += ks[i];
        });
        applyPressure(sim, ks, dt);
        error = pass();
        ++it;
    }
    return it;
}

template <class Pass>
int DfsphSolver::solveConjugateGradient(Simulation& sim, Field<Real>& total, double tolerance, int minIterations,
                                        int maxIterations, double dt, Pass&& pass, double& error) {
    const std::size_t n = sim.fluid().size();
    const auto& fn = sim.fluidNeighbors();
    const auto& bn = sim.boundaryNeighbors();
    const auto& kernel = sim.kernel();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const Real V = sim.particleVolume();
    Real* kt = total.data();
    Real* xk = kappaStep_->data();  // the solution κ of this solve
    Real* r = error_->data();       // b, then the residual
    Real* p = direction_->data();
    Real* q = product_->data();
    Vec3* mp = mp_->data();
    const std::uint8_t* active = active_->data();
    const Real* alpha = alpha_->data();
    const double dt2 = dt * dt;
    const Real precond = Real(1.0 / dt2);  // z = α r / Δt² ≈ (Δt² A_ii)⁻¹ r
    auto& red = sim.reducer();

    error = pass();
    int it = 0;
    // Outer loop: the active set is the particles with b > 0 (compressed); inactive particles keep κ = 0.
    for (int outer = 0; outer < 4 && (error > tolerance || it < minIterations) && it < maxIterations; ++outer) {
        forEachParticle(n, [&](std::size_t i) {
            xk[i] = 0;
            if (!active[i]) r[i] = 0;
            p[i] = alpha[i] * precond * r[i];
        });
        double rz = red.sum(n, [&](std::size_t i) { return double(r[i]) * double(p[i]); });
        if (!(rz > 0)) break;
        while (it < maxIterations) {
            // q = Δt² D M p on the active set.
            applyM(sim, p, mp);
            forEachParticle(n, [&](std::size_t i) {
                if (!active[i]) {
                    q[i] = 0;
                    return;
                }
                const Vec3 xi = x[i], ui = mp[i];
                Real s = 0;
                for (const Index* j = fn.begin(i); j != fn.end(i); ++j) s += (ui - mp[*j]).dot(kernel.gradW(xi - x[*j]));
                s *= V;
                for (const Index* b = bn.begin(i); b != bn.end(i); ++b) s += psi[*b] * ui.dot(kernel.gradW(xi - xb[*b]));
                q[i] = Real(dt2) * s;
            });
            const double pq = red.sum(n, [&](std::size_t i) { return double(p[i]) * double(q[i]); });
            if (!(pq > 0)) break;
            const Real a = Real(rz / pq);
            // The residual is the remaining predicted error of each active particle (the prediction is
            // linear in v), so its mean magnitude is the solver's error measure.
            const double resid = red.sum(n, [&](std::size_t i) {
                if (!active[i]) return 0.0;
                xk[i] += a * p[i];
                r[i] -= a * q[i];
                return double(std::abs(r[i]));
            });
            ++it;
            if (resid / double(n) <= tolerance && it >= minIterations) break;
            const double rzNew = red.sum(n, [&](std::size_t i) { return double(r[i]) * alpha[i] * precond * double(r[i]); });
            const Real beta = Real(rzNew / rz);
            rz = rzNew;
            forEachParticle(n, [&](std::size_t i) {
                if (active[i]) p[i] = alpha[i] * precond * r[i] + beta * p[i];
            });
        }
        applyPressure(sim, xk, dt);
        forEachParticle(n, [&](std::size_t i) { kt[i] += xk[i]; });
        error = pass();  // the true predicted error, including particles the new pressure compressed
    }
    return it;
}

void DfsphSolver::solveDivergence(Simulation& sim, StepReport& report) {
    const auto& ps = sim.settings().pressure;
    const double dt = sim.dt();
    const double tolerance = ps.maxDivergenceErrorPercent * 0.01;
    double error = 0;
    report.divergenceIterations = solve(sim, *kappaV_, tolerance, ps.minDivergenceIterations,
                                        ps.maxDivergenceIterations, dt, [&] { return divergencePass(sim, dt); }, error);
    report.divergenceErrorPercent = error * 100.0;
    report.divergenceCapped = error > tolerance;
}

void DfsphSolver::solveDensity(Simulation& sim, StepReport& report) {
    const auto& ps = sim.settings().pressure;
    const double dt = sim.dt();
    const double tolerance = ps.maxDensityErrorPercent * 0.01;
    double error = 0;
    report.pressureIterations = solve(sim, *kappa_, tolerance, ps.minIterations, ps.maxIterations, dt,
                                      [&] { return densityPass(sim, dt); }, error);
    report.densityErrorPercent = error * 100.0;
    report.pressureCapped = error > tolerance;
}

}  // namespace swirl
