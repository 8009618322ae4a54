#include "fluid/effects/micropolar.h"

#include "fluid/simulation.h"
#include "fluid/sph_operators.h"

#include <type_traits>

namespace swirl {

void Micropolar::attach(Simulation& sim) {
    omega_ = &sim.fluid().add<Vec3>("micropolar.omega", Vec3::Zero());
    alpha_ = &sim.fluid().addScratch<Vec3>("micropolar.alpha", Vec3::Zero());
    inverseDensity_ = &sim.fluid().addScratch<Real>("micropolar.inverse_density", Real(0));
    // Angular velocity of boundary particles: zero for static walls, set by the coupling layer for bodies.
    sim.boundary().add<Vec3>("omega", Vec3::Zero());
    if (s_.omegaSmoothing != 0) sim.requestKernelValues();
}

void Micropolar::addAccelerations(Simulation& sim) {
    const ParticleStore& f = sim.fluid();
    const auto& fn = sim.fluidNeighbors();
    const auto& bn = sim.boundaryNeighbors();
    const Vec3* x = f.get<Vec3>("x").data();
    const Vec3* v = f.get<Vec3>("v").data();
    const Real* rho = f.get<Real>("density").data();
    Vec3* a = sim.fluid().get<Vec3>("a").data();
    const Vec3* w = omega_->data();
    Vec3* alpha = alpha_->data();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    const Vec3* vb = sim.boundary().get<Vec3>("v").data();
    const Vec3* wb = sim.boundary().get<Vec3>("omega").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const Real m = sim.particleMass(), rho0 = sim.restDensity();
    const Real transfer = Real(s_.viscosity + s_.transferCoefficient);  // ν + ν_t
    const Real nu = Real(s_.viscosity), zeta = Real(s_.rotationalViscosity);
    const Real invTheta = Real(1.0 / s_.microinertia);
    const Vec3 tau = s_.torque.cast<Real>();
    const bool hasTorque = !s_.torque.isZero();
    const OperatorContext ops = sim.operators();
    const Real invRho0Sq = Real(1) / (rho0 * rho0);
    const WallGhosts* ghosts = sim.wallGhosts();

    // 1/ρ per particle, so that the pair loop neither divides nor loads more than ω_j and 1/ρ_j for the
    // ω_j/ρ_j² of the curl and the m/ρ_j of the ω-XSPH sum (16 bytes per neighbour instead of 28).
    Real* invRho = inverseDensity_->data();
    forEachParticle(f.size(), [&](std::size_t i) { invRho[i] = Real(1) / rho[i]; });
    const Real smoothingRate = Real(s_.omegaSmoothing / sim.dt());  // η/Δt'
    // Rigid bodies feel the opposite of the linear transfer force (and ν Δv) their particles exert.
    BoundaryReactions* reactions = sim.boundaryReactions();
    const double reactionScale = double(m) * double(rho0 * transfer);

    forEachParticle(f.size(), [&](std::size_t i) {
        const Vec3 xi = x[i], vi = v[i], wi = w[i], wri = wi * (invRho[i] * invRho[i]);
        Vec3 linear = Vec3::Zero();  // Σ m_j (ω_i/ρ_i² + ω_j/ρ_j²) × ∇W_ij  (m_j = m: applied after the loop)
        Vec3 curl = Vec3::Zero();    // Σ m_j (v_i − v_j) × ∇W_ij
        Vec3 smooth = Vec3::Zero();  // Σ (m_j/ρ_j)(ω_j − ω_i) W_ij
        const Index* nj = fn.begin(i);
        const Real* fj = fn.gradFactors(i);
        const Index count = fn.count(i);
        // One pass over the list for the three sums (j loaded once); the ω-XSPH sum only when η ≠ 0, decided
        // outside the loop so that each version is a branch-free loop.
        auto pairSums = [&](auto withSmoothing) {
            const Real* Wj = withSmoothing ? fn.kernelValues(i) : nullptr;
            for (Index n = 0; n < count; ++n) {
                const Index j = nj[n];
                const Vec3 g = fj[n] * (xi - x[j]);
                const Vec3 wj = w[j];
                const Real ij = invRho[j];
                linear += (wri + (ij * ij) * wj).cross(g);
                curl += (vi - v[j]).cross(g);
                if constexpr (decltype(withSmoothing)::value)
                    smooth += (ij * Wj[n]) * (wj - wi);  // m_j/ρ_j = m/ρ_j: m applied after the loop
            }
        };
        if (smoothingRate != Real(0))
            pairSums(std::true_type{});
        else
            pairSums(std::false_type{});
        linear *= m;
        curl *= m;
        smooth *= m;
        const Index* nb = bn.begin(i);
        const Real* fb = bn.gradFactors(i);
        for (Index n = 0, c = bn.count(i); n < c; ++n) {
            const Index b = nb[n];
            const Real mb = psi[b] * rho0;
            if (smoothingRate != Real(0)) smooth += (psi[b] * bn.kernelValues(i)[n]) * (wb[b] - wi);
            if (ghosts && ghosts->replacesSample(b)) continue;  // the wall's ghosts stand in for it
            const Vec3 g = fb[n] * (xi - xb[b]);
            const Vec3 lb = mb * (wri + wb[b] * invRho0Sq).cross(g);
            linear += lb;
            curl += mb * (vi - vb[b]).cross(g);
            if (reactions && transfer != Real(0)) reactions->add(i, b, xb[b], reactionScale * lb.cast<double>());
        }
        if (ghosts) {
            // Mirrored fluid particles (mass m, their source's density): ω/ρ² mirrored like ω.
            const NeighborList& gn = ghosts->neighbors();
            const Index* ng = gn.begin(i);
            const Real* fg = gn.gradFactors(i);
            const Vec3* xg = ghosts->positions();
            const Index* src = ghosts->sources();
            Vec3 gl = Vec3::Zero(), gc = Vec3::Zero();
            for (Index n = 0, c = gn.count(i); n < c; ++n) {
                const Index k = ng[n], j = src[k];
                const Vec3 g = fg[n] * (xi - xg[k]);
                gl += (wri + ghosts->microrotation(k, w[j] * (invRho[j] * invRho[j]))).cross(g);
                gc += (vi - ghosts->velocity(k, v[j])).cross(g);
            }
            linear += m * gl;
            curl += m * gc;
        }
        if (transfer != Real(0)) a[i] -= (rho0 * transfer) * linear;
        if (nu != Real(0)) {
            a[i] += nu * laplacian(ops, i, v, vb);
            if (reactions)
                forEachLaplacianBoundaryTerm(ops, i, v, vb, [&](Index b, const Vec3& term) {
                    reactions->add(i, b, xb[b], -double(m) * double(nu) * term.cast<double>());
                });
        }
        Vec3 ang = transfer * ((rho0 / (rho[i] * rho[i])) * curl - Real(2) * wi);
        if (zeta != Real(0)) ang += zeta * laplacian(ops, i, w, wb, GhostMirror::Microrotation);
        if (hasTorque) ang += tau / rho[i];
        alpha[i] = invTheta * ang + smoothingRate * smooth;
    });
}

void Micropolar::filterVelocities(Simulation& sim) {
    Vec3* w = omega_->data();
    const Vec3* alpha = alpha_->data();
    const Real dt = Real(sim.dt());
    forEachParticle(sim.fluid().size(), [&](std::size_t i) { w[i] += dt * alpha[i]; });
}

}  // namespace swirl
