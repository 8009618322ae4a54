#include "fluid/effects/vorticity_confinement.h"

#include "fluid/simulation.h"
#include "fluid/sph_operators.h"

namespace swirl {

void VorticityConfinement::attach(Simulation& sim) {
    curl_ = &sim.fluid().addScratch<Vec3>("vc.curl", Vec3::Zero());
    norm_ = &sim.fluid().addScratch<Real>("vc.curl_norm", Real(0));
}

void VorticityConfinement::addAccelerations(Simulation& sim) {
    const auto& fn = sim.fluidNeighbors();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    Vec3* v = sim.fluid().get<Vec3>("v").data();
    Real* rho = sim.fluid().get<Real>("density").data();
    // The curl reads v_j and ρ_j, the gradient |ω_j| and ρ_j: a distributed simulation's halo gets them first.
    sim.refreshHalo(v);
    sim.refreshHalo(rho);
    Vec3* a = sim.fluid().get<Vec3>("a").data();
    const OperatorContext ops = sim.operators();
    const Vec3* vb = sim.boundary().get<Vec3>("v").data();
    Vec3* curl = curl_->data();
    Real* norm = norm_->data();
    const std::size_t n = sim.ownedCount();
    forEachParticle(n, [&](std::size_t i) {
        curl[i] = differenceCurl(ops, i, v, vb, s_.wallsInCurl);
        norm[i] = curl[i].norm();
    });
    sim.refreshHalo(norm);
    const Real m = sim.particleMass();
    const Real eps = Real(s_.epsilon);
    forEachParticle(n, [&](std::size_t i) {
        // ∇|ω| by the difference gradient Σ_j V_j (|ω_j| − |ω_i|) ∇W_ij (fluid neighbors only: the wall has
        // no vorticity of its own to point at).
        const Vec3 xi = x[i];
        Vec3 g = Vec3::Zero();
        const Index* nj = fn.begin(i);
        const Real* fj = fn.gradFactors(i);
        for (Index k = 0, c = fn.count(i); k < c; ++k) {
            const Index j = nj[k];
            g += (m / rho[j] * (norm[j] - norm[i]) * fj[k]) * (xi - x[j]);
        }
        const Real len = g.norm();
        if (len > Real(1e-12)) a[i] += eps * (g / len).cross(curl[i]);
    });
}

}  // namespace swirl
