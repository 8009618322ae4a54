// The neighbour passes every DFSPH solve runs (fluid/dfsph.cpp, fluid/dfsph_bounded_cg.cpp): M κ, D u and
// the two-at-a-time matrix products of the CG solves. Internal to the fluid layer.
#pragma once

#include "fluid/neighborhood.h"
#include "fluid/parallel.h"
#include "fluid/simulation.h"
#include "fluid/types.h"

#include <algorithm>
#include <cstdint>

namespace swirl {

// The data every DFSPH pass reads, gathered once per call.
struct DfsphPassData {
    const NeighborList& fn;
    const NeighborList& bn;
    const Vec3* x;
    Vec3* v;
    const Vec3* xb;
    const Vec3* vb;
    const Real* psi;
    Real V;

    explicit DfsphPassData(Simulation& sim)
        : fn(sim.fluidNeighbors()),
          bn(sim.boundaryNeighbors()),
          x(sim.fluid().get<Vec3>("x").data()),
          v(sim.fluid().get<Vec3>("v").data()),
          xb(sim.boundary().get<Vec3>("x").data()),
          vb(sim.boundary().get<Vec3>("v").data()),
          psi(sim.boundary().get<Real>("volume").data()),
          V(sim.particleVolume()) {}

    // (M κ)_i = V Σ_j (κ_i + κ_j) ∇W_ij + κ_i Σ_b ψ_b ∇W_ib.
    Vec3 pressureGradient(std::size_t i, const Real* k) const {
        const Vec3 xi = x[i];
        const Real ki = k[i];
        const Index* nj = fn.begin(i);
        const Real* fj = fn.gradFactors(i);
        Vec3 a = Vec3::Zero();
        for (Index n = 0, c = fn.count(i); n < c; ++n) {
            const Index j = nj[n];
            a += ((ki + k[j]) * fj[n]) * (xi - x[j]);
        }
        return pressureGradientBoundary(i, k, a);
    }

    // pressureGradient of i0 and i1 together. Each particle's sum runs in its own list order, so the results
    // are bit-identical to two calls; but the two chains of dependent FMAs are independent and overlap, where
    // one particle's chain alone waits on the FMA latency every pair (docs/performance.md, "physical floor").
    void pressureGradient2(std::size_t i0, std::size_t i1, const Real* k, Vec3& out0, Vec3& out1) const {
        const Vec3 x0 = x[i0], x1 = x[i1];
        const Real k0 = k[i0], k1 = k[i1];
        const Index *nj0 = fn.begin(i0), *nj1 = fn.begin(i1);
        const Real *fj0 = fn.gradFactors(i0), *fj1 = fn.gradFactors(i1);
        const Index c0 = fn.count(i0), c1 = fn.count(i1);
        Vec3 a0 = Vec3::Zero(), a1 = Vec3::Zero();
        Index n = 0;
        for (const Index c = std::min(c0, c1); n < c; ++n) {
            const Index j0 = nj0[n], j1 = nj1[n];
            a0 += ((k0 + k[j0]) * fj0[n]) * (x0 - x[j0]);
            a1 += ((k1 + k[j1]) * fj1[n]) * (x1 - x[j1]);
        }
        for (Index m = n; m < c0; ++m) a0 += ((k0 + k[nj0[m]]) * fj0[m]) * (x0 - x[nj0[m]]);
        for (Index m = n; m < c1; ++m) a1 += ((k1 + k[nj1[m]]) * fj1[m]) * (x1 - x[nj1[m]]);
        out0 = pressureGradientBoundary(i0, k, a0);
        out1 = pressureGradientBoundary(i1, k, a1);
    }

    // V times the fluid sum `a`, plus κ_i Σ_b ψ_b ∇W_ib.
    Vec3 pressureGradientBoundary(std::size_t i, const Real* k, Vec3 a) const {
        const Vec3 xi = x[i];
        const Real ki = k[i];
        a *= V;
        if (ki != Real(0)) {
            const Index* nb = bn.begin(i);
            const Real* fb = bn.gradFactors(i);
            Vec3 gb = Vec3::Zero();
            for (Index n = 0, c = bn.count(i); n < c; ++n) gb += (psi[nb[n]] * fb[n]) * (xi - xb[nb[n]]);
            a += ki * gb;
        }
        return a;
    }

    // (D u)_i = V Σ_j (u_i − u_j)·∇W_ij + Σ_b ψ_b (u_i − u_b)·∇W_ib, with u_b the boundary velocity
    // when `boundaryU` is given, else 0.
    Real divergence(std::size_t i, const Vec3* u, const Vec3* boundaryU) const {
        const Vec3 xi = x[i], ui = u[i];
        const Index* nj = fn.begin(i);
        const Real* fj = fn.gradFactors(i);
        Real s = 0;
        for (Index n = 0, c = fn.count(i); n < c; ++n) {
            const Index j = nj[n];
            s += fj[n] * (ui - u[j]).dot(xi - x[j]);
        }
        return divergenceBoundary(i, u, boundaryU, s);
    }

    // divergence of i0 and i1 together, bit-identical to two calls (see pressureGradient2).
    void divergence2(std::size_t i0, std::size_t i1, const Vec3* u, const Vec3* boundaryU, Real& out0,
                     Real& out1) const {
        const Vec3 x0 = x[i0], u0 = u[i0], x1 = x[i1], u1 = u[i1];
        const Index *nj0 = fn.begin(i0), *nj1 = fn.begin(i1);
        const Real *fj0 = fn.gradFactors(i0), *fj1 = fn.gradFactors(i1);
        const Index c0 = fn.count(i0), c1 = fn.count(i1);
        Real s0 = 0, s1 = 0;
        Index n = 0;
        for (const Index c = std::min(c0, c1); n < c; ++n) {
            const Index j0 = nj0[n], j1 = nj1[n];
            s0 += fj0[n] * (u0 - u[j0]).dot(x0 - x[j0]);
            s1 += fj1[n] * (u1 - u[j1]).dot(x1 - x[j1]);
        }
        for (Index m = n; m < c0; ++m) s0 += fj0[m] * (u0 - u[nj0[m]]).dot(x0 - x[nj0[m]]);
        for (Index m = n; m < c1; ++m) s1 += fj1[m] * (u1 - u[nj1[m]]).dot(x1 - x[nj1[m]]);
        out0 = divergenceBoundary(i0, u, boundaryU, s0);
        out1 = divergenceBoundary(i1, u, boundaryU, s1);
    }

    // V times the fluid sum `s`, plus the boundary sum.
    Real divergenceBoundary(std::size_t i, const Vec3* u, const Vec3* boundaryU, Real s) const {
        const Vec3 xi = x[i], ui = u[i];
        s *= V;
        const Index* nb = bn.begin(i);
        const Real* fb = bn.gradFactors(i);
        for (Index n = 0, c = bn.count(i); n < c; ++n) {
            const Index b = nb[n];
            const Vec3 ub = boundaryU ? Vec3(ui - boundaryU[b]) : ui;
            s += psi[b] * fb[n] * ub.dot(xi - xb[b]);
        }
        return s;
    }
};

namespace dfsph_detail {

// mp = M p over all particles, two at a time (bit-identical to one at a time, faster: see pressureGradient2).
inline void multiplyPressureGradient(const DfsphPassData& d, std::size_t n, const Real* p, Vec3* mp) {
    forEachChunk(n, [&](std::size_t b, std::size_t e) {
        std::size_t i = b;
        for (; i + 1 < e; i += 2) d.pressureGradient2(i, i + 1, p, mp[i], mp[i + 1]);
        if (i < e) mp[i] = d.pressureGradient(i, p);
    });
}

// out[i] = (D u)_i for every i in [begin, end) for which need(i), taken two at a time in particle order
// (bit-identical to one at a time, see pressureGradient2).
template <class Need>
inline void divergencesTwoAtATime(const DfsphPassData& d, std::size_t begin, std::size_t end, Need&& need,
                                  const Vec3* u, const Vec3* boundaryU, Real* out) {
    std::size_t waiting = end;  // a particle that needs its divergence and has no partner yet
    for (std::size_t i = begin; i < end; ++i) {
        if (!need(i)) continue;
        if (waiting == end) {
            waiting = i;
            continue;
        }
        d.divergence2(waiting, i, u, boundaryU, out[waiting], out[i]);
        waiting = end;
    }
    if (waiting != end) out[waiting] = d.divergence(waiting, u, boundaryU);
}

// u_i −= Δt (M κ)_i over all particles, two at a time (bit-identical to one at a time).
inline void subtractPressureGradient(const DfsphPassData& d, std::size_t n, const Real* k, Real dt, Vec3* u) {
    forEachChunk(n, [&](std::size_t b, std::size_t e) {
        std::size_t i = b;
        for (; i + 1 < e; i += 2) {
            Vec3 g0, g1;
            d.pressureGradient2(i, i + 1, k, g0, g1);
            u[i] -= dt * g0;
            u[i + 1] -= dt * g1;
        }
        if (i < e) u[i] -= dt * d.pressureGradient(i, k);
    });
}

// q = Δt² D mp on the active set (0 elsewhere), pairs of active particles two at a time.
inline void multiplyDivergence(const DfsphPassData& d, std::size_t n, const Vec3* mp, const std::uint8_t* active,
                               Real dt2, Real* q) {
    forEachChunk(n, [&](std::size_t b, std::size_t e) {
        std::size_t i = b;
        for (; i + 1 < e; i += 2) {
            if (active[i] && active[i + 1]) {
                Real s0, s1;
                d.divergence2(i, i + 1, mp, nullptr, s0, s1);
                q[i] = dt2 * s0;
                q[i + 1] = dt2 * s1;
            } else {
                q[i] = active[i] ? dt2 * d.divergence(i, mp, nullptr) : Real(0);
                q[i + 1] = active[i + 1] ? dt2 * d.divergence(i + 1, mp, nullptr) : Real(0);
            }
        }
        if (i < e) q[i] = active[i] ? dt2 * d.divergence(i, mp, nullptr) : Real(0);
    });
}

// v += Δt M x: takes back the velocity change a solve's κ increment x gave (exact up to round-off: the change
// is linear in x).
inline void undoVelocityChange(Simulation& sim, const DfsphPassData& d, Real* x, Real dt) {
    sim.refreshHalo(x);
    subtractPressureGradient(d, sim.ownedCount(), x, -dt, d.v);
}

// The divergence solve leaves out particles with fewer neighbours (fluid + boundary): free-surface spray.
inline Index divergenceMinNeighbors(const Simulation& sim) {
    const auto& ps = sim.settings().pressure;
    return Index(sim.dimension() == 2 ? ps.minNeighborsDivergence2d : ps.minNeighborsDivergence3d);
}

}  // namespace dfsph_detail

}  // namespace swirl
