// Neighborhood search on a uniform grid with a counting sort.
//
// Design note. The grid covers the simulation domain with cells of edge h (the support radius), indexed
// row-major (x fastest). Each build counts particles per cell, prefix-sums, and scatters particle ids and
// a copy of their positions into cell order; this is a stable counting sort, so the result does not
// depend on threads. Because the x-neighbors of a cell are adjacent in row-major order, the 3 × 3 × 3
// block around a particle is 9 contiguous runs of the sorted arrays (3 in 2D), scanned as streams.
//
// Particles outside the domain are clamped into the border cells. Clamping is monotone and moves a cell
// index by no more than it moves its neighbors', so neighbors stay within ±1 cell and the search stays
// exact; it only gets slower if many particles leave the domain.
//
// Neighbor lists are compact (offsets + ids). They are built per fixed chunk of query particles into
// buffers owned by the search (kept between steps, so a step does not allocate once sizes settle) and
// concatenated in chunk order. The store itself is re-ordered along a Morton curve of cell coordinates
// every few steps (mortonOrder), so that neighbors are also neighbors in memory.
#pragma once

#include "fluid/kernel.h"
#include "fluid/types.h"

#include <algorithm>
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
    // With `markBlocks`, also marks each cell whose 3 × 3 × 3 block of cells holds a particle, so that a search
    // of a sparse grid (the walls' samples: most fluid particles have none within reach) rejects a query point
    // in an empty block by one load: blockEmpty.
    void build(const GridSpec& spec, const Vec3* x, std::size_t n, bool markBlocks = false);

    // The linear index of x's (clamped) cell.
    std::size_t cellIndex(const Vec3& x) const {
        const auto c = spec_.cellOf(x);
        return spec_.linear(c[0], c[1], c[2]);
    }

    // Whether the grid was built with markBlocks and no particle lies in the cells within one cell of x's cell.
    bool blockEmpty(const Vec3& x) const {
        return !blockOccupied_.empty() && !blockOccupied_[cellIndex(x)];
    }

    const GridSpec& spec() const { return spec_; }
    std::size_t size() const { return sortedIds_.size(); }
    const Index* sortedIds() const { return sortedIds_.data(); }
    // Positions in cell order, one array per coordinate so that a run of candidates is a stream.
    const Real* sortedX() const { return sx_.data(); }
    const Real* sortedY() const { return sy_.data(); }
    const Real* sortedZ() const { return sz_.data(); }
    Vec3 sortedPosition(std::size_t k) const { return Vec3(sx_[k], sy_[k], sz_[k]); }
    const Index* cellStart() const { return cellStart_.data(); }

    // The runs [begin, end) of sorted slots (one per cell row along x) that cover every cell within
    // `reach` cells of x's cell; rows whose y–z extent is farther than `radius` from x are skipped.
    // At most kMaxRuns runs.
    static constexpr int kMaxRuns = 25;
    int candidateRuns(const Vec3& x, Real radius, int reach, Index* begin, Index* end) const {
        const auto c = spec_.cellOf(x);
        const int x0 = std::max(c[0] - reach, 0), x1 = std::min(c[0] + reach, spec_.dims[0] - 1);
        const int y0 = std::max(c[1] - reach, 0), y1 = std::min(c[1] + reach, spec_.dims[1] - 1);
        const int z0 = std::max(c[2] - reach, 0), z1 = std::min(c[2] + reach, spec_.dims[2] - 1);
        const double cs = spec_.cellSize, r2 = double(radius) * radius;
        // Distance from x to the slab of cells k along axis a, 0 inside it, and 0 for the border slabs:
        // those also hold every clamped particle beyond the grid, so they are never pruned.
        auto slabDistance2 = [&](int a, int k) {
            if (k == 0 || k == spec_.dims[a] - 1) return 0.0;
            const double lo = spec_.origin[a] + k * cs;
            const double d = std::max({lo - double(x[a]), double(x[a]) - (lo + cs), 0.0});
            return d * d;
        };
        double dy2[5], dz2[5];  // reach ≤ 2
        for (int y = y0; y <= y1; ++y) dy2[y - y0] = slabDistance2(1, y);
        for (int z = z0; z <= z1; ++z) dz2[z - z0] = slabDistance2(2, z);
        // Every row is written and kept only if near enough: which rows are pruned depends on where x lies in
        // its cell, so a branch on it is mispredicted often (6 % of the bench's search).
        int runs = 0;
        for (int z = z0; z <= z1; ++z)
            for (int y = y0; y <= y1; ++y) {
                const Index* row = cellStart_.data() + spec_.linear(x0, y, z);
                begin[runs] = row[0];
                end[runs] = row[x1 - x0 + 1];
                runs += int(dy2[y - y0] + dz2[z - z0] < r2);
            }
        return runs;
    }

    std::size_t memoryBytes() const;

private:
    GridSpec spec_;
    std::vector<Index> cellStart_;  // cellCount + 1 prefix offsets into the sorted arrays
    std::vector<Index> sortedIds_;
    std::vector<Real> sx_, sy_, sz_;
    std::vector<Index> cellOfParticle_;
    std::vector<std::uint8_t> blockOccupied_, blockScratch_;  // per cell, with markBlocks only

    void markOccupiedBlocks();
};

// Compact neighbor lists, stored in the per-chunk buffers they were built in (no concatenation copy).
// With a kernel, each pair also carries f_ij with ∇W_ij = f_ij (x_i − x_j), valid until positions change.
class NeighborList {
public:
    std::size_t particleCount() const { return count_.size(); }
    Index count(std::size_t i) const { return count_[i]; }
    const Index* begin(std::size_t i) const { return ids_[i / kChunkSize].data() + start_[i]; }
    const Index* end(std::size_t i) const { return begin(i) + count_[i]; }
    // f_ij for the pairs of i, in list order (only if built with a kernel).
    const Real* gradFactors(std::size_t i) const { return grad_[i / kChunkSize].data() + start_[i]; }
    // W_ij for the pairs of i, in list order (only if built with storeKernelValues).
    const Real* kernelValues(std::size_t i) const { return w_[i / kChunkSize].data() + start_[i]; }
    std::size_t totalPairs() const { return totalPairs_; }
    std::size_t memoryBytes() const;

private:
    friend void findNeighbors(const Vec3*, std::size_t, const CellGrid&, Real, bool, const CubicSplineKernel*,
                              NeighborList&, const Real*, Real*, bool);
    static constexpr std::size_t kChunkSize = 512;  // = kChunk of parallel.h
    std::vector<Index> start_, count_;               // per particle: offset in its chunk's buffer, count
    std::vector<std::vector<Index>> ids_;            // per chunk; only grows (the used part is start+count)
    std::vector<std::vector<Real>> grad_;            // per chunk, parallel to ids_
    std::vector<std::vector<Real>> w_;               // per chunk, parallel to ids_ (only when requested)
    std::vector<std::size_t> used_;                  // per chunk: pairs written (scratch of the search)
    std::size_t totalPairs_ = 0;
};

// Lists, for each query point, the grid particles closer than `radius`. With `excludeSelf` the query
// points are the grid's own particles and i is not its own neighbor. With a kernel, also stores the
// gradient factor of each pair and, if `kernelSum` is given, writes kernelSum[i] = Σ_j w_j W_ij over the
// neighbors found (w_j = weights[j] by grid particle id, or 1 without weights): the density sum comes
// for free with the distances. Buffers are reused between calls, so a step does not allocate once
// sizes settle. With `storeKernelValues` (and a kernel) each pair also keeps W_ij, for effects that
// smooth with W (XSPH, micropolar) and would otherwise take a square root per pair again.
void findNeighbors(const Vec3* xq, std::size_t nq, const CellGrid& grid, Real radius, bool excludeSelf,
                   const CubicSplineKernel* kernel, NeighborList& out, const Real* weights = nullptr,
                   Real* kernelSum = nullptr, bool storeKernelValues = false);

// Spreads the low 21 bits of v so that there are two zero bits between each (bit k goes to bit 3k): one axis of
// a Morton code.
std::uint64_t spreadBits3(std::uint64_t v);

// Permutation that sorts particles along the Morton (Z-order) curve of their grid cells; ties keep
// index order, so the result is deterministic.
void mortonOrder(const GridSpec& spec, const Vec3* x, std::size_t n, std::vector<Index>& order,
                 std::vector<std::uint64_t>& keyScratch);

}  // namespace swirl
