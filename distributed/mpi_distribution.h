// A Simulation's fluid shared over MPI ranks (fluid/distribution.h implemented with domain.h).
//
// Contract. Construct one on every rank and give it to Simulation::setDistribution before initialize()
// (buildScene's last argument). Every rank builds the same scene; rank 0's particles are kept and
// the others' dropped, then initialize() cuts the regions and sends each particle to its owner. Ids are global and
// never reused: the scene's particles are 0 … N−1 in scene order, an emitter's get the next ones (rank 0 adds
// them), and a sink leaves gaps.
// Cells are of edge h over the settings' domain grown by h, the same grid on every rank. Re-cuts come at the
// simulation's sort steps, weighted by pairs; the halo is every persistent field of the particles in the cells
// next to a rank's cells (exact for a search radius ≤ h).
#pragma once

#include "distributed/communicator.h"
#include "distributed/domain.h"
#include "fluid/distribution.h"
#include "fluid/settings.h"

#include <memory>

namespace swirl {

class MpiDistribution final : public Distribution {
public:
    // The persistent field with each particle's global id (8 B per particle, only under a distribution).
    static constexpr const char* kIdField = "distributed.id";

    explicit MpiDistribution(const Communicator& comm) : comm_(comm) {}

    void attach(const FluidSettings& settings) override;
    void dropHalo(ParticleStore& fluid) override;
    void migrate(ParticleStore& fluid, const std::vector<double>* workWeights) override;
    // Rank 0 takes new particles; every rank counts them, so the next id is the same everywhere.
    bool takesNewParticles() const override { return comm_.rank() == 0; }
    void numberNewParticles(ParticleStore& fluid, std::size_t count) override;
    void appendHalo(ParticleStore& fluid) override;
    std::size_t ownedCount() const override { return owned_; }
    void refreshHalo(void* values, std::size_t elementBytes) override;
    void sum(double* values, int count) override;
    double max(double value) override;
    // The partition's first key per rank, then the next global id; restoring checks that the checkpoint was written
    // on as many ranks.
    std::vector<std::uint64_t> saveState() const override;
    void restoreState(const std::vector<std::uint64_t>& state, std::size_t owned) override;

    const Domain& domain() const { return *domain_; }
    double lastImbalance() const { return imbalance_; }  // work over the mean, at the last re-cut

    // Where this rank's time in MPI went, s (waiting for slower ranks included), and what it sent.
    struct Traffic {
        double migrateSeconds = 0, haloSeconds = 0, refreshSeconds = 0, reduceSeconds = 0;
        std::uint64_t haloBytes = 0;  // appended halos and refreshes, sent by this rank
        long refreshes = 0, reductions = 0;
        double seconds() const { return migrateSeconds + haloSeconds + refreshSeconds + reduceSeconds; }
    };
    const Traffic& traffic() const { return traffic_; }
    void resetTraffic() { traffic_ = {}; }

private:
    const Communicator& comm_;
    std::unique_ptr<Domain> domain_;  // from attach
    std::size_t owned_ = 0;
    bool started_ = false;
    std::uint64_t nextId_ = 0;  // the id of the next particle an emitter adds (the same on every rank)
    double imbalance_ = 1;
    Traffic traffic_;
    std::size_t recordBytes_ = 0;  // persistent bytes per particle, at the last halo
};

}  // namespace swirl
