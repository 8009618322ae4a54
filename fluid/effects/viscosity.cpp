#include "fluid/effects/viscosity.h"

#include "fluid/simulation.h"
#include "fluid/sph_operators.h"

#include <algorithm>

namespace swirl {

void Viscosity::addAccelerations(Simulation& sim) {
    const OperatorContext ops = sim.operators();
    Vec3* v = sim.fluid().get<Vec3>("v").data();
    // The Laplacian reads v_j and ρ_j: a distributed simulation's halo gets this step's values first.
    sim.refreshHalo(v);
    sim.refreshHalo(sim.fluid().get<Real>("density").data());
    const Vec3* vb = sim.boundary().get<Vec3>("v").data();
    Vec3* a = sim.fluid().get<Vec3>("a").data();
    const Real nu = Real(nu_);
    if (!sim.energyAccounting()) {
        forEachParticle(sim.ownedCount(), [&](std::size_t i) { a[i] += nu * laplacian(ops, i, v, vb); });
    } else {
        // The same pass also sums, for the bounded micropolar transfer's budget and energy.csv, a lid's power
        // through ν Δv (external) and the viscosity's dissipation (physical).
        const double mnu = sim.particleMass() * double(nu);
        const bool lid = sim.hasSlidingWalls();
        const std::size_t staticEnd = std::min(sim.movingBoundaryBegin(), sim.boundary().size());
        sim.addPowers(powerReducer_.sum(sim.ownedCount(), [&](std::size_t i) {
            a[i] += nu * laplacian(ops, i, v, vb);
            PowerSums p;
            if (lid) p.external = mnu * double(laplacianWallVelocityPart(ops, i, vb, staticEnd).dot(v[i]));
            p.physical = mnu * double(laplacianDissipation(ops, i, v, vb, staticEnd));
            return p;
        }));
    }
    // Rigid bodies feel the opposite of the viscous force their particles exert on the fluid.
    if (BoundaryReactions* reactions = sim.boundaryReactions()) {
        const double m = sim.particleMass();
        const Vec3* xb = sim.boundary().get<Vec3>("x").data();
        forEachParticle(sim.ownedCount(), [&](std::size_t i) {
            forEachLaplacianBoundaryTerm(ops, i, v, vb, [&](Index b, const Vec3& term) {
                reactions->add(i, b, xb[b], -m * double(nu) * term.cast<double>());
            });
        });
    }
}

}  // namespace swirl
