// Which rank owns which cells: contiguous pieces of the Morton (Z-order) curve of the grid's cells.
//
// Contract. The curve is that of the cells of one global GridSpec (cells of edge h, the support radius, the
// same on every rank). A cell's key is its 63-bit Morton code (21 bits per axis, so no wrap-around up to
// 2,097,152 cells per axis). Rank r owns the keys in [firstKey(r), firstKey(r + 1)); rank 0's range starts at
// 0 and the last rank's runs to the end of the curve, so every cell has exactly one owner. A cell is never
// split between ranks: a rank's region is a union of whole cells, which is what makes the halo exact
// (domain.h). `balanced` places the cuts so that each rank's share of the weight is as close to 1/ranks as
// whole cells allow; it depends only on its input, so every rank that gets the same histogram gets the same
// partition. No MPI here: the histogram is gathered by the caller.
#pragma once

#include "fluid/neighborhood.h"

#include <array>
#include <cstdint>
#include <vector>

namespace swirl {

// The 63-bit Morton code of cell (x, y, z), x in the lowest bit; each coordinate in [0, 2^21).
std::uint64_t cellMortonKey(const std::array<int, 3>& cell);

// Key of the cell that holds x on `spec` (clamped into the grid, as the neighbour search clamps).
inline std::uint64_t mortonKeyOf(const GridSpec& spec, const Vec3& x) { return cellMortonKey(spec.cellOf(x)); }

struct CellWeight {
    std::uint64_t key = 0;
    double weight = 0;  // work in the cell: fluid + boundary particles
};

class MortonPartition {
public:
    // One rank owning the whole curve.
    MortonPartition() : firstKey_{0} {}

    // Cuts for `ranks` pieces of near-equal weight. `cells` is sorted by key, each key once. Rank r's piece
    // starts at the first cell whose preceding weight reaches r · W / ranks, so a rank may own no cell when
    // one cell outweighs a whole share.
    static MortonPartition balanced(const std::vector<CellWeight>& cells, int ranks);

    // The partition with these first keys (one per rank, as firstKey gives them: a checkpoint's); throws
    // std::invalid_argument unless they start at 0 and do not decrease.
    static MortonPartition fromFirstKeys(std::vector<std::uint64_t> firstKeys);
    const std::vector<std::uint64_t>& firstKeys() const { return firstKey_; }

    int ranks() const { return int(firstKey_.size()); }
    std::uint64_t firstKey(int rank) const { return firstKey_[std::size_t(rank)]; }
    int owner(std::uint64_t key) const;

    // Largest rank weight over the mean, for `cells` under this partition (1 = perfect balance).
    double imbalance(const std::vector<CellWeight>& cells) const;

private:
    std::vector<std::uint64_t> firstKey_;  // per rank, non-decreasing, firstKey_[0] = 0
};

// The ranks other than `self` that own a cell of the 3 × 3 × 3 block around `cell` (3 × 3 in a grid one cell
// thick), ascending, written to `ranks` (room for 27); returns how many. A particle in `cell` is in each one's
// halo (domain.h).
int neighbourOwners(const MortonPartition& partition, const GridSpec& cells, const std::array<int, 3>& cell, int self, int* ranks);

// What a partition implies for a set of particles, per rank: the particles it owns and the halo it would
// receive (the same counts Domain::buildHalo gives under MPI, computed in one process, for planning).
struct HaloCensus {
    std::vector<std::size_t> owned, halo;
};
HaloCensus haloCensus(const MortonPartition& partition, const GridSpec& cells, const Vec3* x, std::size_t n);

}  // namespace swirl
