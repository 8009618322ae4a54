// How a Simulation shares its fluid with other processes. The distributed layer implements it with MPI
// (distributed/mpi_distribution.h), so that fluid/ stays free of MPI; without one a Simulation is alone: it owns
// every particle and its sums are its own, and no code path changes.
//
// Contract. With a distribution the fluid store holds [owned | halo]: the particles this process steps, then
// copies of other processes' particles near them (every persistent field), appended before the neighbour search
// and dropped before the next step's migration. Loops that update, integrate or sum run over the owned
// particles only; the search queries the owned among all; a pass that reads a neighbour's field j refreshes the
// halo's copies of that field first (`refreshHalo`). Every call is collective: all processes make it, in the
// same order.
#pragma once

#include "fluid/particle_store.h"
#include "fluid/settings.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace swirl {

class Distribution {
public:
    virtual ~Distribution() = default;

    // The simulation's settings (domain, support radius, dimension), once, when it initializes.
    virtual void attach(const FluidSettings& settings) = 0;

    // Drops the halo: the store then holds only this process's particles, which effects may add to and remove from
    // (emitters, sinks) before the migration. The first call of a step.
    virtual void dropHalo(ParticleStore& fluid) = 0;
    // Sends the particles (the store's, the halo dropped) that left this process's region to their owners and
    // receives those that entered it. With `workWeights` (one per particle: its pairs, the work of its passes) the
    // regions are first re-cut so that every process holds the same work.
    virtual void migrate(ParticleStore& fluid, const std::vector<double>* workWeights) = 0;
    // New particles (an emitter's layer): every process is offered the same ones, in the same order; this one adds
    // them when it returns true (exactly one process does), and then numbers the `count` it appended last.
    virtual bool takesNewParticles() const = 0;
    virtual void numberNewParticles(ParticleStore& fluid, std::size_t count) = 0;
    // Appends the halo after the owned particles.
    virtual void appendHalo(ParticleStore& fluid) = 0;
    virtual std::size_t ownedCount() const = 0;
    // values[owned + k] = the owner's value of halo particle k, `elementBytes` each.
    virtual void refreshHalo(void* values, std::size_t elementBytes) = 0;
    // values[k] = Σ over processes of values[k], added in a fixed order (the same bits on every process).
    virtual void sum(double* values, int count) = 0;
    virtual double max(double value) = 0;

    // Checkpoints: what a resumed run needs besides the particles (the regions' cuts, the next id), and its restore once the fluid
    // store holds exactly this process's owned particles as the checkpoint kept them (`owned` of them).
    virtual std::vector<std::uint64_t> saveState() const = 0;
    virtual void restoreState(const std::vector<std::uint64_t>& state, std::size_t owned) = 0;
};

}  // namespace swirl
