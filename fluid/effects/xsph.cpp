#include "fluid/effects/xsph.h"

#include "fluid/simulation.h"

namespace swirl {

void Xsph::attach(Simulation& sim) { dv_ = &sim.fluid().addScratch<Vec3>("xsph.dv", Vec3::Zero()); }

void Xsph::filterVelocities(Simulation& sim) {
    const auto& fn = sim.fluidNeighbors();
    const auto& bn = sim.boundaryNeighbors();
    const auto& kernel = sim.kernel();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Real* rho = sim.fluid().get<Real>("density").data();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    const Vec3* vb = sim.boundary().get<Vec3>("v").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const Real m = sim.particleMass();
    const Real eps = Real(epsilon_);
    Vec3* dv = dv_->data();
    const std::size_t n = sim.fluid().size();
    forEachParticle(n, [&](std::size_t i) {
        const Vec3 xi = x[i], vi = v[i];
        Vec3 s = Vec3::Zero();
        for (const Index* j = fn.begin(i); j != fn.end(i); ++j)
            s += (m / rho[*j] * kernel.W(xi - x[*j])) * (v[*j] - vi);
        for (const Index* b = bn.begin(i); b != bn.end(i); ++b) s += (psi[*b] * kernel.W(xi - xb[*b])) * (vb[*b] - vi);
        dv[i] = eps * s;
    });
    forEachParticle(n, [&](std::size_t i) { v[i] += dv[i]; });
}

}  // namespace swirl
