#include "distributed/morton_partition.h"

#include <algorithm>
#include <stdexcept>

namespace swirl {


std::uint64_t cellMortonKey(const std::array<int, 3>& c) {
    return spreadBits3(std::uint64_t(c[0])) | spreadBits3(std::uint64_t(c[1])) << 1 | spreadBits3(std::uint64_t(c[2])) << 2;
}

MortonPartition MortonPartition::balanced(const std::vector<CellWeight>& cells, int ranks) {
    if (ranks < 1) throw std::invalid_argument("MortonPartition: at least one rank");
    for (std::size_t k = 1; k < cells.size(); ++k)
        if (cells[k].key <= cells[k - 1].key) throw std::invalid_argument("MortonPartition: cells not sorted by key");
    MortonPartition p;
    p.firstKey_.assign(std::size_t(ranks), 0);
    double total = 0;
    for (const CellWeight& c : cells) total += c.weight;
    // Cut r goes at the cell boundary nearest to the weight r · W / ranks: before the cell k that the target
    // falls in, or after it, whichever is closer (ties after). Cuts never move backwards.
    std::size_t k = 0;
    double before = 0;  // weight of cells [0, k)
    for (int r = 1; r < ranks; ++r) {
        const double target = total * r / ranks;
        while (k < cells.size() && before + cells[k].weight < target) before += cells[k++].weight;
        std::size_t cut = k;
        if (k < cells.size() && target - before >= before + cells[k].weight - target) {
            before += cells[k++].weight;
            cut = k;
        }
        // Past the last cell: those ranks own the empty end of the curve.
        p.firstKey_[std::size_t(r)] = cut < cells.size() ? cells[cut].key : (cells.empty() ? 0 : cells.back().key + 1);
    }
    return p;
}

int MortonPartition::owner(std::uint64_t key) const {
    // The last rank whose first key is ≤ key (ranks owning nothing share a first key with their successor).
    const auto it = std::upper_bound(firstKey_.begin(), firstKey_.end(), key);
    return int(it - firstKey_.begin()) - 1;
}

double MortonPartition::imbalance(const std::vector<CellWeight>& cells) const {
    std::vector<double> w(firstKey_.size(), 0.0);
    double total = 0;
    for (const CellWeight& c : cells) {
        w[std::size_t(owner(c.key))] += c.weight;
        total += c.weight;
    }
    if (total <= 0) return 1;
    return *std::max_element(w.begin(), w.end()) / (total / double(w.size()));
}

int neighbourOwners(const MortonPartition& partition, const GridSpec& cells, const std::array<int, 3>& c, int self, int* ranks) {
    // A Morton key grows with each coordinate, so the block's keys lie between those of its lowest and highest
    // corners: when one rank owns both, it owns the whole block (most cells: two keys instead of 27).
    std::array<int, 3> lo, hi;
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::max(c[a] - 1, 0);
        hi[a] = std::min(c[a] + 1, cells.dims[a] - 1);
    }
    const int first = partition.owner(cellMortonKey(lo)), last = partition.owner(cellMortonKey(hi));
    if (first == last) {
        if (first == self) return 0;
        ranks[0] = first;
        return 1;
    }
    int count = 0;
    const int zr = cells.dims[2] > 1 ? 1 : 0;
    for (int dz = -zr; dz <= zr; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const std::array<int, 3> n{c[0] + dx, c[1] + dy, c[2] + dz};
                if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= cells.dims[0] || n[1] >= cells.dims[1] || n[2] >= cells.dims[2])
                    continue;
                const int r = partition.owner(cellMortonKey(n));
                if (r == self || std::find(ranks, ranks + count, r) != ranks + count) continue;
                ranks[count++] = r;
            }
    std::sort(ranks, ranks + count);
    return count;
}

HaloCensus haloCensus(const MortonPartition& partition, const GridSpec& cells, const Vec3* x, std::size_t n) {
    HaloCensus c;
    c.owned.assign(std::size_t(partition.ranks()), 0);
    c.halo.assign(std::size_t(partition.ranks()), 0);
    int ranks[27];
    for (std::size_t i = 0; i < n; ++i) {
        const auto cell = cells.cellOf(x[i]);
        const int self = partition.owner(cellMortonKey(cell));
        ++c.owned[std::size_t(self)];
        const int count = neighbourOwners(partition, cells, cell, self, ranks);
        for (int k = 0; k < count; ++k) ++c.halo[std::size_t(ranks[k])];
    }
    return c;
}

MortonPartition MortonPartition::fromFirstKeys(std::vector<std::uint64_t> firstKeys) {
    if (firstKeys.empty() || firstKeys[0] != 0 || !std::is_sorted(firstKeys.begin(), firstKeys.end()))
        throw std::invalid_argument("a partition's first keys start at 0 and do not decrease");
    MortonPartition p;
    p.firstKey_ = std::move(firstKeys);
    return p;
}

}  // namespace swirl
