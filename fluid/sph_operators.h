// SPH differential operators for one particle, over the neighbor lists and their stored kernel-gradient
// factors (∇W_ij = f_ij x_ij, x_ij = x_i − x_j). Boundary particles enter with their own field values
// (body velocity, body angular velocity; zero for static walls) and mass ψ_b ρ0.
//
// Signs, checked by integration by parts and by tests on rigid rotations:
//   Σ_j V_j (A_i − A_j) × ∇W_ij ≈ +∇×A       (difference curl, Monaghan 1992)
//   −ρ_i Σ_j m_j (A_i/ρ_i² + A_j/ρ_j²) × ∇W_ij ≈ +∇×A   (symmetric curl, Price 2010; paper Section 4)
//   2 Σ_j V_j A_ij (x_ij·∇W_ij) / (|x_ij|² + 0.01 h²) ≈ ΔA   (paper Section 4, after Monaghan 1992)
#pragma once

#include "fluid/neighborhood.h"
#include "fluid/types.h"
#include "fluid/wall_ghosts.h"

namespace swirl {

// The arrays an operator reads for the fluid and the boundary.
struct OperatorContext {
    const NeighborList& fluidNeighbors;
    const NeighborList& boundaryNeighbors;
    const Vec3* x;       // fluid positions
    const Real* rho;     // fluid densities
    Real mass;           // fluid particle mass
    const Vec3* xb;      // boundary positions
    const Real* psi;     // boundary volumes
    Real rho0;
    Real h2;             // support radius squared (for the 0.01 h² regulariser)
    // No-slip wall ghosts (effects.no_slip_walls), or null. When set, they enter the Laplacian with the
    // mass and density of their source and the wall samples they replace leave it (fluid/wall_ghosts.h).
    const WallGhosts* ghosts = nullptr;
};

// How a field is mirrored onto the ghosts: like the velocity (2 v_w − v) or like the microrotation.
enum class GhostMirror { Velocity, Microrotation };

inline Vec3 ghostValue(const WallGhosts& g, Index k, const Vec3& source, GhostMirror m) {
    return m == GhostMirror::Velocity ? g.velocity(k, source) : g.microrotation(k, source);
}

// Difference curl of a per-particle field A (boundary values Ab, or zero if null), ≈ ∇×A at i. Uses the
// rest density for the boundary's density.
inline Vec3 differenceCurl(const OperatorContext& c, std::size_t i, const Vec3* A, const Vec3* Ab, bool withBoundary = true) {
    const Vec3 xi = c.x[i], Ai = A[i];
    Vec3 s = Vec3::Zero();
    const Index* nj = c.fluidNeighbors.begin(i);
    const Real* fj = c.fluidNeighbors.gradFactors(i);
    for (Index n = 0, cnt = c.fluidNeighbors.count(i); n < cnt; ++n) {
        const Index j = nj[n];
        s += (c.mass * fj[n] / c.rho[j]) * (Ai - A[j]).cross(xi - c.x[j]);
    }
    if (!withBoundary) return s;
    const Index* nb = c.boundaryNeighbors.begin(i);
    const Real* fb = c.boundaryNeighbors.gradFactors(i);
    for (Index n = 0, cnt = c.boundaryNeighbors.count(i); n < cnt; ++n) {
        const Index b = nb[n];
        const Vec3 Aib = Ab ? Vec3(Ai - Ab[b]) : Ai;
        s += (c.psi[b] * fb[n]) * Aib.cross(xi - c.xb[b]);
    }
    return s;
}

// Weight of boundary particle b in the Laplacian at i: ψ_b f_ib |x_ib|² / (|x_ib|² + 0.01 h²).
inline Real laplacianBoundaryWeight(const OperatorContext& c, std::size_t i, Index b, Real gradFactor, Real eps) {
    const Real r2 = (c.x[i] - c.xb[b]).squaredNorm();
    return c.psi[b] * gradFactor * r2 / (r2 + eps);
}

// The no-slip ghosts of particle i in the Laplacian: f(k, j, w) for ghost k of fluid particle j with weight
// w = (m/ρ_j) f_ik |x_ik|² / (|x_ik|² + 0.01 h²) (nothing without ghosts).
template <class F>
inline void forEachLaplacianGhost(const OperatorContext& c, std::size_t i, F&& f) {
    if (!c.ghosts) return;
    const Real eps = Real(0.01) * c.h2;
    const NeighborList& gn = c.ghosts->neighbors();
    const Index* ng = gn.begin(i);
    const Real* fg = gn.gradFactors(i);
    const Vec3* xg = c.ghosts->positions();
    const Index* src = c.ghosts->sources();
    for (Index n = 0, cnt = gn.count(i); n < cnt; ++n) {
        const Index k = ng[n], j = src[k];
        const Real r2 = (c.x[i] - xg[k]).squaredNorm();
        f(k, j, c.mass / c.rho[j] * fg[n] * r2 / (r2 + eps));
    }
}

// SPH Laplacian of a per-particle field (boundary values Ab, or zero if null; ghost values mirrored as
// `mirror` says).
inline Vec3 laplacian(const OperatorContext& c, std::size_t i, const Vec3* A, const Vec3* Ab,
                      GhostMirror mirror = GhostMirror::Velocity) {
    const Vec3 xi = c.x[i], Ai = A[i];
    const Real eps = Real(0.01) * c.h2;
    Vec3 s = Vec3::Zero();
    const Index* nj = c.fluidNeighbors.begin(i);
    const Real* fj = c.fluidNeighbors.gradFactors(i);
    for (Index n = 0, cnt = c.fluidNeighbors.count(i); n < cnt; ++n) {
        const Index j = nj[n];
        const Real r2 = (xi - c.x[j]).squaredNorm();
        s += (c.mass / c.rho[j] * fj[n] * r2 / (r2 + eps)) * (Ai - A[j]);
    }
    const Index* nb = c.boundaryNeighbors.begin(i);
    const Real* fb = c.boundaryNeighbors.gradFactors(i);
    for (Index n = 0, cnt = c.boundaryNeighbors.count(i); n < cnt; ++n) {
        const Index b = nb[n];
        if (c.ghosts && c.ghosts->replacesSample(b)) continue;
        const Vec3 Aib = Ab ? Vec3(Ai - Ab[b]) : Ai;
        s += laplacianBoundaryWeight(c, i, b, fb[n], eps) * Aib;
    }
    forEachLaplacianGhost(c, i, [&](Index k, Index j, Real w) { s += w * (Ai - ghostValue(*c.ghosts, k, A[j], mirror)); });
    return Real(2) * s;
}

// The part of laplacian(c, i, v, vb) that the walls' own velocities contribute: the static samples before
// `staticEnd` (moving bodies' samples are left out: their work is counted through their reactions) and the wall
// part of each no-slip ghost's velocity (ghostValue of a zero source). ν m times it, dotted with v_i, is the
// power a sliding wall (a lid) gives fluid particle i through ν Δv.
inline Vec3 laplacianWallVelocityPart(const OperatorContext& c, std::size_t i, const Vec3* vb, std::size_t staticEnd) {
    const Real eps = Real(0.01) * c.h2;
    Vec3 s = Vec3::Zero();
    const Index* nb = c.boundaryNeighbors.begin(i);
    const Real* fb = c.boundaryNeighbors.gradFactors(i);
    for (Index n = 0, cnt = c.boundaryNeighbors.count(i); n < cnt; ++n) {
        const Index b = nb[n];
        if (std::size_t(b) >= staticEnd || (c.ghosts && c.ghosts->replacesSample(b))) continue;
        s -= laplacianBoundaryWeight(c, i, b, fb[n], eps) * vb[b];
    }
    forEachLaplacianGhost(c, i, [&](Index k, Index, Real w) { s -= w * c.ghosts->velocity(k, Vec3::Zero()); });
    return Real(2) * s;
}

// The part of laplacian(c, i, v, vb) · v_i that is dissipation, so that ν m times it is the power the viscosity
// takes out of fluid particle i (≤ 0 where the densities are equal): the fluid pairs' 2 w_ij (v_i − v_j) · v_i;
// a wall sample's or ghost's term with its wall velocity taken out (that part is laplacianWallVelocityPart, a
// lid's power); a moving body's sample with v_i − v_b in place of v_i (the rest, 2 w_ib (v_i − v_b) · v_b, is the
// body's work, counted through its reactions). With those two, ν m Σ_i laplacian · v_i is exactly lid power +
// body work + this dissipation.
inline Real laplacianDissipation(const OperatorContext& c, std::size_t i, const Vec3* v, const Vec3* vb,
                                 std::size_t staticEnd) {
    const Vec3 xi = c.x[i], vi = v[i];
    const Real eps = Real(0.01) * c.h2;
    Real s = 0;
    const Index* nj = c.fluidNeighbors.begin(i);
    const Real* fj = c.fluidNeighbors.gradFactors(i);
    for (Index n = 0, cnt = c.fluidNeighbors.count(i); n < cnt; ++n) {
        const Index j = nj[n];
        const Real r2 = (xi - c.x[j]).squaredNorm();
        s += (c.mass / c.rho[j] * fj[n] * r2 / (r2 + eps)) * (vi - v[j]).dot(vi);
    }
    const Index* nb = c.boundaryNeighbors.begin(i);
    const Real* fb = c.boundaryNeighbors.gradFactors(i);
    for (Index n = 0, cnt = c.boundaryNeighbors.count(i); n < cnt; ++n) {
        const Index b = nb[n];
        if (c.ghosts && c.ghosts->replacesSample(b)) continue;
        const Vec3 rel = std::size_t(b) < staticEnd ? vi : Vec3(vi - vb[b]);
        s += laplacianBoundaryWeight(c, i, b, fb[n], eps) * rel.squaredNorm();
    }
    forEachLaplacianGhost(c, i, [&](Index k, Index j, Real w) {
        s += w * (vi - (c.ghosts->velocity(k, v[j]) - c.ghosts->velocity(k, Vec3::Zero()))).dot(vi);
    });
    return Real(2) * s;
}

// The boundary pair terms of laplacian(): 2 w_ib (A_i − A_b) each, passed to f(b, term) (for the
// reactions on rigid bodies).
template <class F>
inline void forEachLaplacianBoundaryTerm(const OperatorContext& c, std::size_t i, const Vec3* A, const Vec3* Ab, F&& f) {
    const Real eps = Real(0.01) * c.h2;
    const Index* nb = c.boundaryNeighbors.begin(i);
    const Real* fb = c.boundaryNeighbors.gradFactors(i);
    for (Index n = 0, cnt = c.boundaryNeighbors.count(i); n < cnt; ++n) {
        const Index b = nb[n];
        if (c.ghosts && c.ghosts->replacesSample(b)) continue;
        const Vec3 Aib = Ab ? Vec3(A[i] - Ab[b]) : A[i];
        f(b, Vec3(Real(2) * laplacianBoundaryWeight(c, i, b, fb[n], eps) * Aib));
    }
}

}  // namespace swirl
