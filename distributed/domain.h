// A rank's piece of the fluid: migration to the owner, and the halo of other ranks' particles it reads.
//
// Design note (docs/scale-out.md). Space is cut along the Morton curve of a global grid of cells whose edge is
// at least the support radius h (morton_partition.h). A rank owns the particles in its cells. Every neighbour of
// a particle lies in the 3 × 3 × 3 cells around its own (3 × 3 in 2D), so a rank needs exactly the particles of
// other ranks that sit in a cell next to one of its cells: that is its halo. The sender decides: a particle goes
// to every other rank owning one of the cells around its cell. No geometry beyond cell indices, so the halo
// is exact for any shape of region and costs one exchange.
//
// Contract.
// - Every call is collective: all ranks call it, in the same order, with stores holding the same fields.
// - `rebalance` re-cuts the curve so that ranks hold near-equal weight (per particle: its pair count is the
//   work); the result is the same on every rank.
// - `migrate` moves every particle whose cell another rank owns to that rank, with all its persistent fields.
//   Order after it: the kept particles in their order, then the arrivals by source rank, each in its
//   sender's order. Deterministic for a given rank count; no particle is lost or duplicated.
// - `buildHalo` records which owned particles each other rank needs and sends their positions; the halo is
//   ordered by source rank, then by the sender's order. `refreshHalo` resends one field along the same lists,
//   for the stages that read a neighbour's field (valid until the next migrate or buildHalo).
#pragma once

#include "distributed/communicator.h"
#include "distributed/morton_partition.h"
#include "fluid/particle_store.h"

#include <cstring>
#include <string>
#include <vector>

namespace swirl {

struct HaloStats {
    std::size_t sentParticles = 0;      // owned particles sent, counted once per destination rank
    std::size_t receivedParticles = 0;  // halo particles held
    std::size_t positionBytes = 0;      // bytes sent by buildHalo (positions)
};

class Domain {
public:
    // `cells`: the global grid (same on every rank), cell edge ≥ h. `positionField`: the store's Vec3 positions.
    Domain(const Communicator& comm, const GridSpec& cells, std::string positionField = "x");

    const GridSpec& cells() const { return cells_; }
    const MortonPartition& partition() const { return partition_; }
    // Replaces the cuts (a checkpoint's; the same on every rank).
    void setPartition(MortonPartition partition) { partition_ = std::move(partition); }
    int owner(const Vec3& x) const { return partition_.owner(mortonKeyOf(cells_, x)); }

    // Balances the weight of every rank's particles along the curve: weight[i] per particle (1 each if null).
    // The work of a step is a fluid particle's pairs (fluid + boundary neighbours): weighting by them balances
    // the work within 0.4 % up to 64 pieces of the 118k bench, where counting boundary samples as weight
    // left ranks 1.7–2× over the mean (tests/bench/bench_halo.cpp, docs/scale-out.md).
    // Returns the imbalance (largest rank weight over the mean) of the new cuts.
    double rebalance(const Vec3* x, std::size_t n, const double* weight = nullptr);

    // Sends the particles of `store` that another rank owns to it; returns how many left this rank.
    std::size_t migrate(ParticleStore& store);

    void buildHalo(const ParticleStore& owned);
    // buildHalo's lists, then the halo particles appended to `store` after its owned ones, with every
    // persistent field (a simulation's halo, fluid/distribution.h).
    void appendHalo(ParticleStore& store);
    // values[haloBegin + k] = the owner's value of halo particle k (`elementBytes` each), along the last appendHalo's lists
    // (collective; allocates nothing once the halo has reached its size).
    void refreshHalo(void* values, std::size_t elementBytes, std::size_t haloBegin) const;
    const std::vector<Vec3>& haloPositions() const { return haloX_; }
    std::size_t haloSize() const { return stats_.receivedParticles; }
    const HaloStats& haloStats() const { return stats_; }

    // halo[k] = the owner's values[j] of halo particle k, for any plain-value type.
    template <class T>
    void refreshHalo(const T* values, std::vector<T>& halo) const {
        std::vector<std::vector<unsigned char>> send(sendLists_.size());
        for (std::size_t r = 0; r < sendLists_.size(); ++r) {
            send[r].resize(sendLists_[r].size() * sizeof(T));
            for (std::size_t k = 0; k < sendLists_[r].size(); ++k)
                std::memcpy(send[r].data() + k * sizeof(T), static_cast<const void*>(values + sendLists_[r][k]), sizeof(T));
        }
        const auto received = comm_.exchange(send);
        std::size_t total = 0;
        for (const auto& bytes : received) total += bytes.size() / sizeof(T);
        halo.resize(total);
        std::size_t k = 0;
        for (const auto& bytes : received)
            for (std::size_t b = 0; b + sizeof(T) <= bytes.size(); b += sizeof(T))
                std::memcpy(static_cast<void*>(&halo[k++]), bytes.data() + b, sizeof(T));
    }

private:
    void buildSendLists(const Vec3* x, std::size_t n);
    std::vector<std::size_t> haloFrom_;  // per rank: the halo particles it sent at the last appendHalo
    // The migration's and the halo's buffers, reused: a step allocates nothing here once they have grown.
    std::vector<FieldBase*> fields_;
    std::vector<std::vector<unsigned char>> records_;  // per destination rank, packed records
    Communicator::ExchangeBuffers exchange_;
    mutable std::vector<unsigned char> packed_;  // refreshHalo's packing buffer (grows only)
    mutable std::vector<int> sendCounts_, sendDispl_, recvCounts_, recvDispl_;  // bytes, per rank
    const Communicator& comm_;
    GridSpec cells_;
    std::string positionField_;
    MortonPartition partition_;
    std::vector<std::vector<Index>> sendLists_;  // per rank: owned particles it needs, ascending
    std::vector<std::uint64_t> destinations_;    // per particle: the ranks it goes to, as bits (≤ 64 ranks)
    std::vector<int> destination_;               // per particle: its owner (migrate)
    std::vector<std::uint8_t> leaving_;
    std::vector<Index> removeScratch_;
    std::vector<Vec3> haloX_;
    HaloStats stats_;
};

}  // namespace swirl
