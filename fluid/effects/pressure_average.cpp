#include "fluid/effects/pressure_average.h"

#include "fluid/dfsph.h"
#include "fluid/parallel.h"
#include "fluid/simulation.h"

#include <stdexcept>

namespace swirl {

void PressureAverage::attach(Simulation& sim) { sim.fluid().add<Real>(kField, Real(0)); }

void PressureAverage::afterPressure(Simulation& sim) {
    auto& F = sim.fluid();
    Real* impulse = F.get<Real>(kField).data();
    const Real* kd = F.get<Real>("dfsph.kappa").data();
    const Real* kv = F.get<Real>("dfsph.kappa_v").data();
    const Real wv = Real(sim.pressureSolver().divergenceImpulseWeight(sim));
    const Real dt = Real(sim.dt());
    forEachParticle(sim.ownedCount(), [&](std::size_t i) { impulse[i] += (kd[i] + wv * kv[i]) * dt; });
    window_ += sim.dt();
}

void PressureAverage::restart(Simulation& sim) {
    Real* impulse = sim.fluid().get<Real>(kField).data();
    forEachParticle(sim.fluid().size(), [&](std::size_t i) { impulse[i] = 0; });
    window_ = 0;
}

void PressureAverage::restoreState(const std::vector<double>& state) {
    if (state.size() != 1) throw std::invalid_argument(name() + ": expected 1 saved value, got " + std::to_string(state.size()));
    window_ = state[0];
}

}  // namespace swirl
