#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "app/render/vdb_leaf_table.h"

namespace swirl {

// The connected pieces of a sign-filled narrow-band level set (φ < 0 inside): a pool, a sheet, each drop. Labelled
// once on the grid itself, where OpenVDB's segmentSDF builds a grid per piece (a spray frame's thousands of drops
// cost it seconds: docs/performance.md).
//
// Contract:
// - A piece is a face-connected component of the inside: the voxels with φ < 0, active or not, and the tiles of
//   negative value (a deep interior), as in segmentSDF.
// - Every active voxel with φ ≥ 0 that the band connects to a piece takes the label of its face neighbour closest
//   to the surface (least |φ|), pass by pass outwards from the pieces, so that it moves with the piece it borders;
//   active voxels the passes do not reach keep no label (kNone).
// - The labels are numbered in the order of the tree's leaves, then tiles: the same grid gives the same labels on
//   any number of threads; so do the measures.
// - Valid while the grid's topology is unchanged (its values may change: `measure` reads the current ones).
class LevelSetPieces {
public:
    static constexpr std::uint32_t kNone = 0xffffffffu;

    explicit LevelSetPieces(openvdb::FloatGrid& grid);

    std::size_t count() const { return count_; }

    // The piece whose inside holds the voxel ijk (φ < 0 there), or else the piece a band voxel at ijk was
    // labelled with (the one it borders), or kNone.
    std::uint32_t pieceAt(const openvdb::Coord& ijk) const;

    // pieceAt for many voxels on one thread: the tree's nodes (OpenVDB's accessor) and the last leaf found are
    // kept between calls, which neighbouring voxels mostly share (the same pieces as pieceAt).
    class Lookup {
    public:
        explicit Lookup(const LevelSetPieces& pieces) : pieces_(pieces), acc_(pieces.grid_.getConstAccessor()) {}
        std::uint32_t operator()(const openvdb::Coord& ijk);

    private:
        const LevelSetPieces& pieces_;
        openvdb::FloatGrid::ConstAccessor acc_;
        openvdb::Coord leafOrigin_{openvdb::Coord::max()};
        int leaf_ = -1;
    };

    // Per piece, OpenVDB's LevelSetMeasure over its labelled active voxels (a smeared Dirac δ of half width 1.5
    // voxels; area Σ δ |∇φ| dx², volume ⅓ Σ δ (x · ∇φ) dx³ with central differences), in m² and m³.
    struct Measure {
        double area = 0, volume = 0;
    };
    // With `only`, the pieces s with only[s] = 0 are left at zero (their voxels skipped); the others as without.
    std::vector<Measure> measure(const std::vector<std::uint8_t>* only = nullptr) const;

    // Calls f(piece, ijk, φ&) for every labelled active voxel, in parallel over leaves (f may change only φ).
    template <class F>
    void forEachLabelledVoxel(F f) const;

private:
    // Returns each leaf's voxels inside (φ < 0), which labelBand starts from.
    std::vector<vdb_leaves::LeafMask> labelInside();
    void labelBand(std::vector<vdb_leaves::LeafMask> inside);
    // The entry of the negative tile holding ijk (its node while labelling, then its piece), or kNone.
    std::uint32_t tileAt(const openvdb::Coord& ijk) const;
    // The same, given the depth and value the tree or an accessor reads at ijk (kNone unless a negative tile).
    std::uint32_t tileAt(const openvdb::Coord& ijk, int depth, float value) const;

    openvdb::FloatGrid& grid_;
    vdb_leaves::LeafTable table_;
    // Per leaf voxel. Left uninitialised when allocated: labelLeaf writes every entry, leaves in parallel, so a
    // spray frame's 40 MB are not zero-filled first by one thread (83 ms of first-touch page faults).
    std::unique_ptr<std::uint32_t[]> labels_;
    std::vector<std::pair<std::pair<int, openvdb::Coord>, std::uint32_t>> tiles_;  // ((depth, origin), label), sorted
    std::size_t count_ = 0;
};

}  // namespace swirl

#include <tbb/parallel_for.h>

namespace swirl {

template <class F>
void LevelSetPieces::forEachLabelledVoxel(F f) const {
    tbb::parallel_for(std::size_t(0), table_.leaves.size(), [&](std::size_t l) {
        vdb_leaves::Leaf& leaf = *table_.leaves[l];
        for (auto v = leaf.beginValueOn(); v; ++v) {
            const std::uint32_t label = labels_[l * vdb_leaves::kLeafVoxels + v.pos()];
            if (label == kNone) continue;
            float phi = *v;
            f(label, v.getCoord(), phi);
            v.setValue(phi);
        }
    });
}

}  // namespace swirl
