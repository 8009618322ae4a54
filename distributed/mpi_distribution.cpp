#include "distributed/mpi_distribution.h"

#include <chrono>
#include <stdexcept>
#include <string>

namespace swirl {

namespace {
struct Stopwatch {
    double& total;
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    ~Stopwatch() { total += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
};
}  // namespace

void MpiDistribution::attach(const FluidSettings& settings) {
    const double h = settings.supportRadius();
    domain_ = std::make_unique<Domain>(comm_, GridSpec::covering(settings.domain.expanded(h), h, settings.dimension));
}

void MpiDistribution::migrate(ParticleStore& fluid, const std::vector<double>* workWeights) {
    const Stopwatch watch{traffic_.migrateSeconds};
    if (!started_) {
        // Every rank built the same scene: rank 0's copy of its particles is the one kept, numbered in scene
        // order by a global id that travels with each particle (outputs and tests name particles by it).
        nextId_ = fluid.size();
        owned_ = comm_.rank() == 0 ? fluid.size() : 0;
        fluid.resize(owned_);
        Field<std::uint64_t>& id = fluid.add<std::uint64_t>(kIdField, 0);
        for (std::size_t i = 0; i < owned_; ++i) id[i] = i;
        started_ = true;
    }
    owned_ = fluid.size();  // the halo was dropped; effects may have added or removed particles since
    if (workWeights && workWeights->size() < owned_)
        throw std::logic_error("MpiDistribution: fewer work weights than particles to re-cut");
    if (workWeights) imbalance_ = domain_->rebalance(fluid.get<Vec3>("x").data(), owned_, workWeights->data());
    domain_->migrate(fluid);
    owned_ = fluid.size();
}

void MpiDistribution::dropHalo(ParticleStore& fluid) {
    if (fluid.size() < owned_) throw std::logic_error("MpiDistribution: the store lost owned particles outside the step");
    fluid.resize(owned_);
}

void MpiDistribution::numberNewParticles(ParticleStore& fluid, std::size_t count) {
    if (takesNewParticles()) {
        std::uint64_t* id = fluid.get<std::uint64_t>(kIdField).data();
        for (std::size_t k = 0; k < count; ++k) id[fluid.size() - count + k] = nextId_ + k;
    }
    nextId_ += count;
}

std::vector<std::uint64_t> MpiDistribution::saveState() const {
    std::vector<std::uint64_t> state = domain_->partition().firstKeys();
    state.push_back(nextId_);
    return state;
}

void MpiDistribution::appendHalo(ParticleStore& fluid) {
    if (fluid.size() != owned_) throw std::logic_error("MpiDistribution: the halo is appended once, after migrate");
    const Stopwatch watch{traffic_.haloSeconds};
    domain_->appendHalo(fluid);
    recordBytes_ = 0;
    for (const std::string& name : fluid.fieldNames())
        if (fluid.find(name)->persistent()) recordBytes_ += fluid.find(name)->elementBytes();
    traffic_.haloBytes += domain_->haloStats().sentParticles * recordBytes_;
}

void MpiDistribution::refreshHalo(void* values, std::size_t elementBytes) {
    const Stopwatch watch{traffic_.refreshSeconds};
    domain_->refreshHalo(values, elementBytes, owned_);
    traffic_.haloBytes += domain_->haloStats().sentParticles * elementBytes;
    ++traffic_.refreshes;
}

void MpiDistribution::sum(double* values, int count) {
    const Stopwatch watch{traffic_.reduceSeconds};
    comm_.sumInRankOrder(values, count);
    ++traffic_.reductions;
}

double MpiDistribution::max(double value) {
    const Stopwatch watch{traffic_.reduceSeconds};
    ++traffic_.reductions;
    return comm_.max(value);
}

void MpiDistribution::restoreState(const std::vector<std::uint64_t>& state, std::size_t owned) {
    if (state.size() != std::size_t(comm_.size()) + 1)
        throw std::invalid_argument("the checkpoint was written on " + std::to_string(int(state.size()) - 1) + " MPI ranks, this run has " +
                                    std::to_string(comm_.size()) + ": resume it on as many");
    domain_->setPartition(MortonPartition::fromFirstKeys(std::vector<std::uint64_t>(state.begin(), state.end() - 1)));
    nextId_ = state.back();
    owned_ = owned;
    started_ = true;
}

}  // namespace swirl
