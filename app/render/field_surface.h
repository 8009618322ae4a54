// The stages shared by the surfaces built from the SPH field (Zhu & Bridson's distance to the weighted mean,
// app/render/zhu_bridson_surface.h; Yu & Turk's anisotropic colour field, app/render/yu_turk_surface.h):
//   band mask (particles missing neighbours on some side, dilated) → the method's raw φ on the mask's voxels →
//   redistancing (|∇φ| = 1, crossing kept) → clip to the tanks → trim to the band → each piece offset to its own
//   particles' volume → trim to the final band.
// Only the φ stage differs between the methods.
#pragma once

#include "app/render/vdb_export.h"

#include <openvdb/openvdb.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace swirl::field_surface {

using openvdb::Coord;
using V3 = openvdb::Vec3d;  // swirl::Vec3d is Eigen's
using LeafRange = openvdb::tree::LeafManager<openvdb::FloatTree>::LeafRange;

// Zhu & Bridson's kernel k(s) = max(0, 1 − s²)³ of s² = |d|² / R²: smooth, compact, no square root.
inline double kernel(double s2) { return s2 < 1 ? (1 - s2) * (1 - s2) * (1 - s2) : 0; }

// Particles binned in cubic cells of side R: a ball of radius R meets the 3³ cells around its centre's. The cells
// are sorted by (x, y, z) and the particles by cell ("slots"), with a copy of their positions in slot order, so
// that the cells of one (x, y) column within a z range hold one contiguous run of slots: a box's particles are
// read as a few runs of consecutive positions, not gathered one by one through the particles' own order.
class CellIndex {
public:
    CellIndex(const ParticleView& p, double R);
    // Particle i's position (input order).
    V3 position(std::size_t i) const { return V3(p_.position[i][0], p_.position[i][1], p_.position[i][2]); }
    // The position of the particle in slot k, that is of particle order()[k].
    V3 slotPosition(std::size_t k) const { return V3(x_[k], y_[k], z_[k]); }
    // Calls f(first, last) for the runs of slots [first, last) in the cells that meet the box [lo − R, hi + R] (a
    // superset of the particles within R of the box): one run per (x, y) column, columns by x then y, each run by
    // z then index.
    template <class F>
    void forEachRunInBox(const V3& lo, const V3& hi, F&& f) const {
        const Coord a = cellOf(lo) - Coord(1), b = cellOf(hi) + Coord(1);
        for (int cx = a.x(); cx <= b.x(); ++cx)
            for (int cy = a.y(); cy <= b.y(); ++cy) {
                const auto col = std::lower_bound(columns_.begin(), columns_.end(), std::make_pair(cx, cy));
                if (col == columns_.end() || *col != std::make_pair(cx, cy)) continue;
                const std::size_t c = std::size_t(col - columns_.begin());
                const auto first = cells_.begin() + std::ptrdiff_t(columnBegin_[c]);
                const auto last = cells_.begin() + std::ptrdiff_t(columnBegin_[c + 1]);
                const auto from = std::lower_bound(first, last, Coord(cx, cy, a.z()));
                const auto to = std::upper_bound(from, last, Coord(cx, cy, b.z()));
                if (from != to) f(begin_[std::size_t(from - cells_.begin())], begin_[std::size_t(to - cells_.begin())]);
            }
    }
    // Calls f(i) for every particle i in the runs of forEachRunInBox, in their order.
    template <class F>
    void forEachInBox(const V3& lo, const V3& hi, F&& f) const {
        forEachRunInBox(lo, hi, [&](std::size_t first, std::size_t last) {
            for (std::size_t k = first; k < last; ++k) f(order_[k]);
        });
    }

    // Calls f(first, last, candidates) for every occupied cell, cells in parallel: its particles are order()[first,
    // last), and `candidates` holds the positions of the particles in the 3³ cells around it (a superset of those
    // within R of any point of the cell) in forEachInBox's order, as three coordinate arrays for the SIMD kernel
    // sums.
    struct Candidates {
        std::vector<double> x, y, z;
        void clear() { x.clear(), y.clear(), z.clear(); }
        std::size_t size() const { return x.size(); }
    };
    template <class F>
    void forEachCellWithCandidates(F&& f) const {
        forEachCellWithCandidates(f, [](std::size_t, std::size_t) { return true; });
    }
    // The same for the cells where wanted(first, last) holds; the others' candidates are not gathered. With
    // reach k the candidates come from the (2k + 1)³ cells around (a superset of those within k R).
    template <class F, class W>
    void forEachCellWithCandidates(F&& f, W&& wanted, int reach = 1) const {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells_.size()), [&](const tbb::blocked_range<std::size_t>& r) {
            Candidates candidates;
            const V3 extra((reach - 1) * R_);
            for (std::size_t c = r.begin(); c != r.end(); ++c) {
                if (!wanted(begin_[c], begin_[c + 1])) continue;
                candidates.clear();
                const V3 x = slotPosition(begin_[c]);
                forEachRunInBox(x - extra, x + extra, [&](std::size_t first, std::size_t last) {
                    candidates.x.insert(candidates.x.end(), x_.begin() + std::ptrdiff_t(first), x_.begin() + std::ptrdiff_t(last));
                    candidates.y.insert(candidates.y.end(), y_.begin() + std::ptrdiff_t(first), y_.begin() + std::ptrdiff_t(last));
                    candidates.z.insert(candidates.z.end(), z_.begin() + std::ptrdiff_t(first), z_.begin() + std::ptrdiff_t(last));
                });
                f(begin_[c], begin_[c + 1], candidates);
            }
        });
    }
    const std::vector<std::uint32_t>& order() const { return order_; }
    double radius() const { return R_; }

private:
    Coord cellOf(const V3& x) const {
        return Coord(int(std::floor(x[0] / R_)), int(std::floor(x[1] / R_)), int(std::floor(x[2] / R_)));
    }
    const ParticleView& p_;
    double R_;
    std::vector<Coord> cells_;                    // occupied cells, sorted
    std::vector<std::size_t> begin_;              // cell c's slots are [begin_[c], begin_[c + 1])
    std::vector<std::uint32_t> order_;            // the particle in each slot
    std::vector<Real> x_, y_, z_;                 // positions by slot (m)
    std::vector<std::pair<int, int>> columns_;    // the occupied (x, y) columns, sorted
    std::vector<std::size_t> columnBegin_;        // column c's cells are [columnBegin_[c], columnBegin_[c + 1])
};

// Σ_j k(|x_j − x|² / R²) and Σ_j k (x_j − x) over the resting lattice of spacing 2r, outer layer at z = 0 when
// halfSpace (else the full lattice), for x = (u, v, h) in units of r (R in units of r: Rr).
void latticeSums(double Rr, double u, double v, double h, bool halfSpace, double& sum, V3& moment);

// The kernel sum at a particle of the full resting lattice (itself included).
double fullLatticeSum(double Rr);

// Σ_j k(|x_j − x| / R) and Σ_j k(…) (x_j − x) over the candidates (R⁻² = invR2, m⁻²).
void kernelSums(const CellIndex::Candidates& c, const V3& x, double invR2, double& sum, V3& moment);

// The same voxels as OpenVDB's dilateActiveValues by `cube` steps over the 26 neighbours (NN_FACE_EDGE_VERTEX)
// and then `diamond` over the 6 face neighbours (NN_FACE), IGNORE_TILES, for a mask without active tiles; as bit
// operations on its leaves, in parallel.
void dilateMask(openvdb::MaskGrid& mask, int cube, int diamond);

// OpenVDB's signed flood fill of one leaf (tools::SignedFloodFillOp's leaf pass, the same values): each inactive
// voxel becomes −band where the last active voxel before it in the leaf's scan is inside, else band. The scan
// carries a sign along each row (x, y, ·) from the row's start, which is (x, y, 0) where that is active, else the
// start of row (x, y − 1), or for y = 0 that of row (x − 1, 0), the first active voxel's sign before the first.
// A leaf with no active voxel takes its first voxel's sign. As bits, a word (8 rows) at a time: OpenVDB's loop
// tests and branches per voxel, and was most of a trim.
void floodFillLeaf(openvdb::FloatTree::LeafNodeType& leaf, float band);

// A grid with the mask's voxels active, background +band (m): what a φ stage fills, leaf by leaf.
openvdb::FloatGrid::Ptr gridOnMask(const openvdb::MaskGrid& mask, float band);

// The method's φ stage: the raw φ (< 0 inside, its zero crossing the surface, clamped to ±wideBand, m) on every
// voxel of the band mask. `seeds[i]` is 1 for the particles that seeded the mask (the outer layer and spray).
using PhiStage = std::function<openvdb::FloatGrid::Ptr(const CellIndex& cells, const openvdb::MaskGrid& mask,
                                                       const std::vector<char>& seeds, float wideBand)>;

// The pipeline above on voxels of size dx (m), final half width halfWidth (voxels), kernel radius R (m) of the
// cell index and the band mask. `reach` (m): how far beyond a seed's centre the surface may lie (the mask is
// dilated by reach + the wide band). Empty input: an empty level set. With tanks the surface is clipped to their
// union (φ = max(φ, φ_tanks)). The grid is named "surface", class level set. With `stages`, each stage's wall time
// is added to it (cell index, band mask, phi, redistancing, clip and trim, pieces: …, final trim).
openvdb::FloatGrid::Ptr buildFieldSurface(const ParticleView& p, double dx, double halfWidth, double R, double reach,
                                          const std::vector<Aabb>& tanks, const PhiStage& phi,
                                          StageTimer* stages = nullptr);

}  // namespace swirl::field_surface
