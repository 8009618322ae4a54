#include "fluid/neighborhood.h"

#include "fluid/parallel.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace swirl {

GridSpec GridSpec::covering(const Aabb& box, double cellSize, int dimension) {
    GridSpec g;
    g.cellSize = cellSize;
    g.invCell = 1.0 / cellSize;
    g.origin = box.min;
    for (int a = 0; a < 3; ++a) {
        const double extent = std::max(0.0, box.max[a] - box.min[a]);
        g.dims[a] = std::max(1, int(std::ceil(extent / cellSize)));
    }
    if (dimension == 2) {
        g.dims[2] = 1;
        g.origin[2] = -0.5 * cellSize;
    }
    if (double(g.dims[0]) * g.dims[1] * g.dims[2] > 2.0e9)
        throw std::runtime_error("simulation domain too large for the neighbourhood grid: more than 2e9 cells");
    return g;
}

void CellGrid::build(const GridSpec& spec, const Vec3* x, std::size_t n) {
    spec_ = spec;
    const std::size_t cells = spec.cellCount();
    cellStart_.assign(cells + 1, 0);
    cellOfParticle_.resize(n);
    sortedIds_.resize(n);
    sortedPos_.resize(n);

    forEachParticle(n, [&](std::size_t i) {
        const auto c = spec_.cellOf(x[i]);
        cellOfParticle_[i] = Index(spec_.linear(c[0], c[1], c[2]));
    });
    // Stable counting sort: serial, O(n + cells), a small share of the search (measured in the bench).
    for (std::size_t i = 0; i < n; ++i) ++cellStart_[cellOfParticle_[i] + 1];
    for (std::size_t c = 0; c < cells; ++c) cellStart_[c + 1] += cellStart_[c];
    // Scatter with a running cursor per cell, kept in cellStart_ shifted by one and restored after.
    for (std::size_t i = 0; i < n; ++i) {
        const Index slot = cellStart_[cellOfParticle_[i]]++;
        sortedIds_[slot] = Index(i);
    }
    for (std::size_t c = cells; c > 0; --c) cellStart_[c] = cellStart_[c - 1];
    cellStart_[0] = 0;
    forEachParticle(n, [&](std::size_t k) { sortedPos_[k] = x[sortedIds_[k]]; });
}

std::size_t CellGrid::memoryBytes() const {
    return (cellStart_.capacity() + sortedIds_.capacity() + cellOfParticle_.capacity()) * sizeof(Index) +
           sortedPos_.capacity() * sizeof(Vec3);
}

void NeighborSearch::find(const Vec3* xq, std::size_t nq, const CellGrid& grid, Real radius, bool excludeSelf,
                          NeighborList& out) {
    const Real r2 = radius * radius;
    const std::size_t chunks = chunkCount(nq);
    if (chunkIds_.size() < chunks) chunkIds_.resize(chunks);
    out.offsets_.resize(nq + 1);
    const Index* ids = grid.sortedIds();
    const Vec3* xs = grid.sortedPositions();

    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t c = r.begin(); c != r.end(); ++c) {
                              std::vector<Index>& buf = chunkIds_[c];
                              buf.clear();
                              const std::size_t b = c * kChunk, e = std::min(nq, b + kChunk);
                              for (std::size_t i = b; i < e; ++i) {
                                  const Vec3 xi = xq[i];
                                  const std::size_t before = buf.size();
                                  grid.forEachCandidate(xi, [&](Index k) {
                                      if ((xs[k] - xi).squaredNorm() < r2) {
                                          const Index j = ids[k];
                                          if (!excludeSelf || j != Index(i)) buf.push_back(j);
                                      }
                                  });
                                  out.offsets_[i + 1] = Index(buf.size() - before);
                              }
                          }
                      },
                      tbb::simple_partitioner());

    out.offsets_[0] = 0;
    for (std::size_t i = 0; i < nq; ++i) out.offsets_[i + 1] += out.offsets_[i];
    out.ids_.resize(out.offsets_[nq]);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t c = r.begin(); c != r.end(); ++c) {
                              const std::vector<Index>& buf = chunkIds_[c];
                              std::copy(buf.begin(), buf.end(), out.ids_.begin() + out.offsets_[c * kChunk]);
                          }
                      });
}

std::size_t NeighborSearch::memoryBytes() const {
    std::size_t bytes = 0;
    for (auto& b : chunkIds_) bytes += b.capacity() * sizeof(Index);
    return bytes;
}

namespace {
// Spreads the low 21 bits of v so that there are two zero bits between each.
std::uint64_t spreadBits3(std::uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
}
}  // namespace

void mortonOrder(const GridSpec& spec, const Vec3* x, std::size_t n, std::vector<Index>& order,
                 std::vector<std::uint64_t>& keys) {
    // The key packs the Morton code (high bits) above the particle index (low 32 bits): unique keys make
    // the parallel sort's result independent of scheduling. Cells beyond 2^10 per axis wrap in the code;
    // that only weakens locality, never correctness.
    keys.resize(n);
    forEachParticle(n, [&](std::size_t i) {
        const auto c = spec.cellOf(x[i]);
        const std::uint64_t code = spreadBits3(std::uint64_t(c[0]) & 0x3ff) |
                                   spreadBits3(std::uint64_t(c[1]) & 0x3ff) << 1 |
                                   spreadBits3(std::uint64_t(c[2]) & 0x3ff) << 2;
        keys[i] = code << 32 | std::uint64_t(i);
    });
    tbb::parallel_sort(keys.begin(), keys.end());
    order.resize(n);
    forEachParticle(n, [&](std::size_t k) { order[k] = Index(keys[k] & 0xffffffffULL); });
}

}  // namespace swirl
