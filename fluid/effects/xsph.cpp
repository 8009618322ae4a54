#include "fluid/effects/xsph.h"

#include "fluid/simulation.h"

#include <algorithm>

namespace swirl {

void Xsph::attach(Simulation& sim) {
    dv_ = &sim.fluid().addScratch<Vec3>("xsph.dv", Vec3::Zero());
    sim.requestKernelValues();
}

void Xsph::beforePressure(Simulation& sim) {
    const auto& fn = sim.fluidNeighbors();
    const auto& bn = sim.boundaryNeighbors();

    Vec3* v = sim.fluid().get<Vec3>("v").data();
    Real* rho = sim.fluid().get<Real>("density").data();
    // The sum reads v_j and ρ_j: a distributed simulation's halo gets this step's values first.
    sim.refreshHalo(v);
    sim.refreshHalo(rho);
    const Vec3* vb = sim.boundary().get<Vec3>("v").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const Real m = sim.particleMass();
    const Real eps = Real(epsilon_);
    Vec3* dv = dv_->data();
    const std::size_t n = sim.ownedCount();
    // Rigid bodies feel the opposite of the momentum their particles' smoothing gave the fluid, over Δt.
    BoundaryReactions* reactions = sim.boundaryReactions();
    const double reactionScale = -double(m) * double(eps) / sim.dt();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    forEachParticle(n, [&](std::size_t i) {
        const Vec3 vi = v[i];
        Vec3 s = Vec3::Zero();
        const Index* nj = fn.begin(i);
        const Real* Wj = fn.kernelValues(i);
        for (Index n = 0, c = fn.count(i); n < c; ++n) s += (m / rho[nj[n]] * Wj[n]) * (v[nj[n]] - vi);
        const Index* nb = bn.begin(i);
        const Real* Wb = bn.kernelValues(i);
        for (Index n = 0, c = bn.count(i); n < c; ++n) {
            const Index b = nb[n];
            const Real w = psi[b] * Wb[n];
            s += w * (vb[b] - vi);
            if (reactions) reactions->add(i, b, xb[b], (reactionScale * double(w)) * (vb[b] - vi).cast<double>());
        }
        dv[i] = eps * s;
    });
    // A lid's share of the smoothing, m ε Σ_b ψ_b W_ib v_b·v_i, for the bounded micropolar transfer's budget.
    if (sim.energyAccounting() && sim.hasSlidingWalls()) {
        const std::size_t staticEnd = std::min(sim.movingBoundaryBegin(), sim.boundary().size());
        sim.addExchangedEnergy(sim.sumOverProcesses(sim.reducer().sum(n, [&](std::size_t i) {
            double e = 0;
            const Index* nb = bn.begin(i);
            const Real* Wb = bn.kernelValues(i);
            for (Index k = 0, c = bn.count(i); k < c; ++k)
                if (std::size_t(nb[k]) < staticEnd) e += double(psi[nb[k]] * Wb[k]) * double(vb[nb[k]].dot(v[i]));
            return double(m) * double(eps) * e;
        })));
    }
    forEachParticle(n, [&](std::size_t i) { v[i] += dv[i]; });
}

}  // namespace swirl
