#include "fluid/effects/no_slip_walls.h"

#include "fluid/simulation.h"

#include <stdexcept>

namespace swirl {

void NoSlipWalls::attach(Simulation& sim) {
    if (!s_.replacedSamples.empty() && s_.replacedSamples.size() != sim.boundary().size())
        throw std::logic_error("NoSlipWalls: one replaced-sample flag per boundary particle");
    const double h = sim.settings().supportRadius();
    ghosts_.configure(s_.walls, s_.replacedSamples,
                      GridSpec::covering(sim.settings().domain.expanded(h), h, sim.dimension()));
    sim.setWallGhosts(&ghosts_);
}

void NoSlipWalls::afterNeighborhood(Simulation& sim) {
    ghosts_.rebuild(sim.fluid().get<Vec3>("x").data(), sim.fluid().size(), sim.kernel());
}

}  // namespace swirl
