#include "distributed/mpi_distribution.h"

#include <stdexcept>

namespace swirl {

void MpiDistribution::attach(const FluidSettings& settings) {
    const double h = settings.supportRadius();
    domain_ = std::make_unique<Domain>(comm_, GridSpec::covering(settings.domain.expanded(h), h, settings.dimension));
}

void MpiDistribution::migrate(ParticleStore& fluid, const std::vector<double>* workWeights) {
    if (!started_) {
        // Every rank built the same scene: rank 0's copy of its particles is the one kept, numbered in scene
        // order by a global id that travels with each particle (outputs and tests name particles by it).
        owned_ = comm_.rank() == 0 ? fluid.size() : 0;
        fluid.resize(owned_);
        Field<std::uint64_t>& id = fluid.add<std::uint64_t>(kIdField, 0);
        for (std::size_t i = 0; i < owned_; ++i) id[i] = i;
        started_ = true;
    }
    fluid.resize(owned_);  // drop the halo
    if (workWeights) imbalance_ = domain_->rebalance(fluid.get<Vec3>("x").data(), owned_, workWeights->data());
    domain_->migrate(fluid);
    owned_ = fluid.size();
}

void MpiDistribution::appendHalo(ParticleStore& fluid) {
    if (fluid.size() != owned_) throw std::logic_error("MpiDistribution: the halo is appended once, after migrate");
    domain_->appendHalo(fluid);
}

}  // namespace swirl
