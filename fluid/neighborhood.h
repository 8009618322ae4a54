// Neighbourhood search on a uniform grid with a counting sort.
//
// Design note. The grid covers the simulation domain with cells of edge h (the support radius), indexed
// row-major (x fastest). Each build counts particles per cell, prefix-sums, and scatters particle ids and
// a copy of their positions into cell order; this is a stable counting sort, so the result does not
// depend on threads. Because the x-neighbours of a cell are adjacent in row-major order, the 3 × 3 × 3
// block around a particle is 9 contiguous runs of the sorted arrays (3 in 2D), scanned as streams.
//
// Particles outside the domain are clamped into the border cells. Clamping is monotone and moves a cell
// index by no more than it moves its neighbours', so neighbours stay within ±1 cell and the search stays
// exact; it only gets slower if many particles leave the domain.
//
// Neighbour lists are compact (offsets + ids). They are built per fixed chunk of query particles into
// buffers owned by the search (kept between steps, so a step does not allocate once sizes settle) and
// concatenated in chunk order. The store itself is re-ordered along a Morton curve of cell coordinates
// every few steps (mortonOrder), so that neighbours are also neighbours in memory.
#pragma once

#include "fluid/types.h"

#include <array>
#include <cstdint>
#include <vector>

namespace swirl {

struct GridSpec {
    Vec3d origin{0, 0, 0};
    double cellSize = 1;
    std::array<int, 3> dims{1, 1, 1};

    // Grid of cells of edge `cellSize` covering `box`, flat in z for 2D.
    static GridSpec covering(const Aabb& box, double cellSize, int dimension);

    std::size_t cellCount() const { return std::size_t(dims[0]) * dims[1] * dims[2]; }
    std::array<int, 3> cellOf(const Vec3& x) const {
        std::array<int, 3> c;
        for (int a = 0; a < 3; ++a) {
            const int v = int(std::floor((double(x[a]) - origin[a]) * invCell));
            c[a] = v < 0 ? 0 : (v >= dims[a] ? dims[a] - 1 : v);
        }
        return c;
    }
    std::size_t linear(int x, int y, int z) const { return std::size_t(x) + std::size_t(dims[0]) * (y + std::size_t(dims[1]) * z); }

    double invCell = 1;
};

class CellGrid {
public:
    void build(const GridSpec& spec, const Vec3* x, std::size_t n);

    const GridSpec& spec() const { return spec_; }
    std::size_t size() const { return sortedIds_.size(); }
    const Index* sortedIds() const { return sortedIds_.data(); }
    const Vec3* sortedPositions() const { return sortedPos_.data(); }
    const Index* cellStart() const { return cellStart_.data(); }

    // Calls f(k) for every sorted slot k in the 3^d cells around x.
    template <class F>
    void forEachCandidate(const Vec3& x, F&& f) const {
        const auto c = spec_.cellOf(x);
        const int x0 = c[0] > 0 ? c[0] - 1 : 0;
        const int x1 = c[0] + 1 < spec_.dims[0] ? c[0] + 1 : c[0];
        const int z0 = c[2] > 0 ? c[2] - 1 : 0;
        const int z1 = c[2] + 1 < spec_.dims[2] ? c[2] + 1 : c[2];
        const int y0 = c[1] > 0 ? c[1] - 1 : 0;
        const int y1 = c[1] + 1 < spec_.dims[1] ? c[1] + 1 : c[1];
        for (int z = z0; z <= z1; ++z)
            for (int y = y0; y <= y1; ++y) {
                const Index b = cellStart_[spec_.linear(x0, y, z)];
                const Index e = cellStart_[spec_.linear(x1, y, z) + 1];
                for (Index k = b; k < e; ++k) f(k);
            }
    }

    std::size_t memoryBytes() const;

private:
    GridSpec spec_;
    std::vector<Index> cellStart_;  // cellCount + 1 prefix offsets into the sorted arrays
    std::vector<Index> sortedIds_;
    std::vector<Vec3> sortedPos_;
    std::vector<Index> cellOfParticle_;
};

class NeighborList {
public:
    std::size_t particleCount() const { return offsets_.empty() ? 0 : offsets_.size() - 1; }
    Index count(std::size_t i) const { return offsets_[i + 1] - offsets_[i]; }
    const Index* begin(std::size_t i) const { return ids_.data() + offsets_[i]; }
    const Index* end(std::size_t i) const { return ids_.data() + offsets_[i + 1]; }
    std::size_t totalPairs() const { return offsets_.empty() ? 0 : offsets_.back(); }
    std::size_t memoryBytes() const { return (offsets_.capacity() + ids_.capacity()) * sizeof(Index); }

private:
    friend class NeighborSearch;
    std::vector<Index> offsets_;
    std::vector<Index> ids_;
};

class NeighborSearch {
public:
    // Lists, for each query point, the grid particles closer than `radius`. With `excludeSelf` the query
    // points are the grid's own particles and i is not its own neighbour.
    void find(const Vec3* xq, std::size_t nq, const CellGrid& grid, Real radius, bool excludeSelf,
              NeighborList& out);
    std::size_t memoryBytes() const;

private:
    std::vector<std::vector<Index>> chunkIds_;
};

// Permutation that sorts particles along the Morton (Z-order) curve of their grid cells; ties keep
// index order, so the result is deterministic.
void mortonOrder(const GridSpec& spec, const Vec3* x, std::size_t n, std::vector<Index>& order,
                 std::vector<std::uint64_t>& keyScratch);

}  // namespace swirl
