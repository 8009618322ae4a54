// "bounded_cg": the DFSPH pressure solve with κ ≥ 0 everywhere, by a primal-dual active-set method whose
// inner solves are preconditioned CG (Hintermüller, Ito & Kunisch 2003, "The primal-dual active set strategy
// as a semismooth Newton method", SIAM J. Optim. 13(3)).
//
// Design note. A free surface may not pull, so the total stiffness κ = κ_warm + x of a solve must stay ≥ 0,
// and a particle with κ = 0 may be expanded but not compressed. With r = b − Δt² A x the predicted error
// (> 0: compressed), that is the linear complementarity problem
//     κ ≥ 0,   r ≤ 0 where κ = 0,   r = 0 where κ > 0,
// the KKT conditions of min ½ xᵀ Δt² A x − bᵀ x subject to κ ≥ 0. Jacobi's clamp max(0, b_i) approaches
// it at Jacobi's O(cond) pace. "cg" solves the equation r = 0 on a set fixed beforehand (every particle
// above −1 %), so a slightly expanded particle in it gets κ < 0: tension, which pulls neighbours in and
// clumps spray into pairs (docs/status.md). Here the set is the unknown:
//   1. guess the free set F: particles with a warm-start κ or compressed (the others sit at κ = 0);
//   2. CG on F (r = 0 there, κ = 0 elsewhere) until its part of the error is below the tolerance;
//      κ may dip below 0 on the way;
//   3. project: particles of F with κ < 0 go to κ = 0 and leave F (one product applies the change);
//   4. release: particles at κ = 0 that are compressed join F;
//   5. repeat from 2 until the error, |r| on F plus max(r, 0) at κ = 0, is below the tolerance, or the sets
//      stop changing.
// Each round after the first starts from the last κ, so it only corrects the surface the sets moved (1.55
// rounds per density solve over the 118k bench's first 150 steps). Tried first and not kept: MPRGP (Dostál & Schöberl 2005), which steps to
// the first bound and restarts CG whenever a step would cross one: at a free surface nearly every step
// does, and it took 17.7 products per solve against Jacobi's 15.9 (closed tank, docs/performance.md).
// The iteration count reported is the number of products Δt² A p (two neighbour passes each).
#include "fluid/boundary_reactions.h"
#include "fluid/dfsph.h"
#include "fluid/dfsph_pass_data.h"
#include "fluid/simulation.h"

#include <algorithm>
#include <cmath>

namespace swirl {

using dfsph_detail::undoVelocityChange;

namespace {

// A particle's place in the bounded system.
enum : std::uint8_t { kOut = 0, kAtZero = 1, kFree = 2 };
// Active-set rounds per solve; each ends with at most one product (the projection).
constexpr int kMaxRounds = 8;

}  // namespace

// The state of one bounded solve: the pointers, the masks and the sweeps its rounds are made of.
struct DfsphSolver::BoundedCg {
    DfsphSolver& solver;
    Simulation& sim;
    const DfsphPassData d;
    const std::size_t n;
    const double count;  // fluid particles over all processes
    Real* kt;            // the total κ, the warm start's until the end
    Real* x;             // the κ this solve adds: κ = kt + x ≥ 0
    Real* r;             // b, then the residual
    Real* p;
    Real* q;
    Vec3* mp;
    std::uint8_t* set;  // kOut, kAtZero or kFree
    const Real* alpha;
    const Real dtR, dt2, precond;  // Δt, Δt², 1/Δt²
    const bool implicitBodies, compressionOnly;

    BoundedCg(DfsphSolver& s, Simulation& simulation, Field<Real>& total, double dt)
        : solver(s),
          sim(simulation),
          d(simulation),
          n(simulation.ownedCount()),
          count(simulation.totalFluidCount()),
          kt(total.data()),
          x(s.kappaStep_->data()),
          r(s.error_->data()),
          p(s.direction_->data()),
          q(s.product_->data()),
          mp(s.mp_->data()),
          set(s.active_->data()),
          alpha(s.alpha_->data()),
          dtR(Real(dt)),
          dt2(Real(dt * dt)),
          precond(Real(1.0 / (dt * dt))),
          implicitBodies(s.prepareImplicitBodies(simulation, d)),
          compressionOnly(simulation.settings().pressure.stopOnCompressionOnly) {}

    bool free(std::size_t i) const { return set[i] == kFree; }
    Real z(std::size_t i) const { return alpha[i] * precond * r[i]; }  // preconditioned residual

    // 1. Who takes part (a gradient to push along and, in the divergence solve, enough neighbours, as in
    // Jacobi) and the first guess of F.
    void guessSets(Index minNeighbors) {
        forEachParticle(n, [&](std::size_t i) {
            const bool in = alpha[i] > 0 && d.fn.count(i) + d.bn.count(i) >= minNeighbors;
            set[i] = !in ? kOut : (kt[i] > 0 || r[i] > 0) ? kFree : kAtZero;
            x[i] = 0;
            if (!in) r[i] = 0;
        });
    }

    BoundedSums measure(std::size_t i) const {
        BoundedSums s;
        if (set[i] == kOut) return s;
        const double ri = double(r[i]), pos = std::max(0.0, ri);
        s.compressed = pos;
        if (free(i)) {
            s.free = compressionOnly ? pos : std::abs(ri);
            s.rz = ri * double(z(i));
        } else {
            s.atZero = pos;
        }
        return s;
    }
    BoundedSums overProcesses(BoundedSums s) const {
        double v[4] = {s.free, s.atZero, s.compressed, s.rz};
        sim.sumOverProcesses(v, 4);
        return BoundedSums{v[0], v[1], v[2], v[3]};
    }
    BoundedSums measureAll() {
        return overProcesses(solver.boundedReducer_.sum(n, [&](std::size_t i) { return measure(i); }));
    }
    double error(const BoundedSums& s) const { return (s.free + s.atZero) / count; }

    // 2. Preconditioned CG on F from the current x. Returns false when the residual grew (A is only
    // semi-definite: see solveConjugateGradient), with the solve's whole velocity change undone.
    bool solveOnFreeSet(BoundedSums& s, double tolerance, int minIterations, int maxIterations, int& it) {
        double rz = s.rz, best = error(s);
        forEachParticle(n, [&](std::size_t i) { p[i] = free(i) ? z(i) : Real(0); });
        while ((s.free / count > tolerance || it < minIterations) && it < maxIterations && rz > 0) {
            const double pq = solver.applySystem(sim, d, implicitBodies, p, mp, q, set, dt2);
            ++it;
            if (!(pq > 0)) break;
            const Real a = Real(rz / pq);
            s = overProcesses(solver.boundedReducer_.sum(n, [&](std::size_t i) {
                d.v[i] -= (dtR * a) * mp[i];
                if (set[i] != kOut) {
                    if (free(i)) x[i] += a * p[i];
                    r[i] -= a * q[i];  // the particles at κ = 0 keep an exact residual for step 4
                }
                return measure(i);
            }));
            if (error(s) > kDivergenceGrowth * best) {
                undoVelocityChange(sim, d, x, dtR);
                return false;
            }
            best = std::min(best, error(s));
            const Real beta = Real(s.rz / rz);
            rz = s.rz;
            forEachParticle(n, [&](std::size_t i) {
                if (free(i)) p[i] = z(i) + beta * p[i];
            });
        }
        return true;
    }

    // 3. κ < 0 on F goes to 0 and leaves F; returns how many did (over all processes).
    double projectTension(int& it) {
        const double projected = sim.sumOverProcesses(sim.reducer().sum(n, [&](std::size_t i) {
            p[i] = 0;
            if (!free(i) || kt[i] + x[i] >= 0) return 0.0;
            p[i] = -kt[i] - x[i];
            set[i] = kAtZero;
            return 1.0;
        }));
        if (projected == 0) return 0;
        solver.applySystem(sim, d, implicitBodies, p, mp, q, set, dt2);
        ++it;
        forEachParticle(n, [&](std::size_t i) {
            d.v[i] -= dtR * mp[i];
            if (set[i] == kOut) return;
            if (p[i] != 0) x[i] = -kt[i];  // exactly κ = 0
            r[i] -= q[i];
        });
        return projected;
    }

    // 4. Compressed particles at κ = 0 join F; returns how many did.
    double releaseCompressed() {
        return sim.sumOverProcesses(sim.reducer().sum(n, [&](std::size_t i) {
            if (set[i] != kAtZero || r[i] <= 0) return 0.0;
            set[i] = kFree;
            return 1.0;
        }));
    }
};

bool DfsphSolver::prepareImplicitBodies(Simulation& sim, const DfsphPassData& d) {
    bodySink_ = sim.boundaryReactions();
    const bool implicitBodies =
        sim.settings().pressure.implicitBodies && bodySink_ && bodySink_->anyResponsive() && nearBody_;
    if (implicitBodies) markParticlesNearBodies(d, sim.ownedCount());
    return implicitBodies;
}

int DfsphSolver::solveBoundedConjugateGradient(Simulation& sim, Field<Real>& total, double tolerance,
                                               int minIterations, int maxIterations, double dt, Index minNeighbors,
                                               double& error, bool& diverged) {
    BoundedCg solve(*this, sim, total, dt);
    solve.guessSets(minNeighbors);
    BoundedSums s = solve.measureAll();
    int it = 0;
    for (int round = 0; round < kMaxRounds; ++round) {
        if (!solve.solveOnFreeSet(s, tolerance, minIterations, maxIterations, it)) {
            diverged = true;
            return it;
        }
        const double projected = solve.projectTension(it);  // even past maxIterations: κ ≥ 0 is the contract
        const double released = solve.releaseCompressed();
        s = solve.measureAll();
        if ((solve.error(s) <= tolerance && it >= minIterations) || it >= maxIterations) break;
        if (projected == 0 && released == 0) break;
    }
    forEachParticle(solve.n, [&](std::size_t i) { solve.kt[i] += solve.x[i]; });
    error = s.compressed / solve.count;
    return it;
}

}  // namespace swirl
