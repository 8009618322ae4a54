#pragma once

#include <openvdb/openvdb.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace swirl {

// A grid that OpenVDB's writer (io::Stream, io::File) writes byte for byte as it writes the grid it wraps, with the
// leaves' buffers encoded in parallel.
//
// Contract:
// - Shares the wrapped grid's tree (a shallow copy: metadata and transform copied, voxels not); the wrapped grid
//   must outlive the write and not change during it.
// - writeBuffers writes the bytes GridT::writeBuffers writes: each leaf's value mask, then its values as
//   io::writeCompressedValues encodes them under the stream's compression flags and background (the only stream
//   settings a leaf reads), leaves in the tree's order (the order OpenVDB's root and internal nodes visit them).
// - Runs of `Run` leaves are encoded into strings by TBB's workers, `Batch` runs at a time, and written in order,
//   so at most one batch's bytes (a few MB at the defaults) are held beside the grid.
// - A grid with multi-pass I/O (point data) is written by OpenVDB's own loop.
//
// Why: OpenVDB encodes the leaves one after the other, and a 1M-particle splash frame's surface spent most of its
// 218 ms of encoding and writing there, on one of the two cores (docs/performance.md).
namespace parallel_encoding {

// The leaves of `tree` in its order (the order OpenVDB's root and internal nodes visit them), every `every`-th.
template <class TreeT>
std::vector<const typename TreeT::LeafNodeType*> leavesOf(const TreeT& tree, std::size_t every = 1) {
    std::vector<const typename TreeT::LeafNodeType*> leaves;
    leaves.reserve(tree.leafCount() / every + 1);
    std::size_t n = 0;
    for (auto it = tree.cbeginLeaf(); it; ++it, ++n)
        if (n % every == 0) leaves.push_back(it.getLeaf());
    return leaves;
}

// The bytes OpenVDB's writer gives leaves[b, e)'s buffers under the compression flags and background, the only
// stream settings a leaf reads.
template <class Leaf>
std::string encoded(const std::vector<const Leaf*>& leaves, std::size_t b, std::size_t e, std::uint32_t compression,
                    const void* background, bool toHalf) {
    std::ostringstream out(std::ios_base::binary);
    openvdb::io::setDataCompression(out, compression);
    openvdb::io::setGridBackgroundValuePtr(out, background);
    for (std::size_t l = b; l < e; ++l) leaves[l]->writeBuffers(out, toHalf);
    return std::move(out).str();
}

}  // namespace parallel_encoding

template <class GridT, std::size_t Run = 256, std::size_t Batch = 32>  // leaves per string, strings per batch
class ParallelEncodedGrid : public GridT {
public:
    explicit ParallelEncodedGrid(GridT& grid) : GridT(grid, openvdb::ShallowCopy()) {}

    void writeBuffers(std::ostream& os) const override {
        if (this->hasMultiPassIO()) return GridT::writeBuffers(os);
        const auto leaves = parallel_encoding::leavesOf(this->constTree());
        const std::uint32_t compression = openvdb::io::getDataCompression(os);
        const void* background = openvdb::io::getGridBackgroundValuePtr(os);
        const bool toHalf = this->saveFloatAsHalf();
        std::vector<std::string> runsBytes(Batch);
        for (std::size_t first = 0; first < leaves.size(); first += Run * Batch) {
            const std::size_t runs = std::min(Batch, (leaves.size() - first + Run - 1) / Run);
            tbb::parallel_for(std::size_t(0), runs, [&](std::size_t r) {
                const std::size_t b = first + r * Run, e = std::min(leaves.size(), b + Run);
                runsBytes[r] = parallel_encoding::encoded(leaves, b, e, compression, background, toHalf);
            });
            for (std::size_t r = 0; r < runs; ++r) os.write(runsBytes[r].data(), std::streamsize(runsBytes[r].size()));
        }
    }
};

// The bytes OpenVDB's writer gives the leaves' buffers of every `every`-th leaf of `grid` (in the tree's order)
// under the stream flags `compression`: a sample, to weigh one encoding against another (a sum, so the same on
// any number of threads).
template <class GridT>
std::size_t sampledLeafBytes(const GridT& grid, std::uint32_t compression, std::size_t every) {
    const auto sample = parallel_encoding::leavesOf(grid.constTree(), every);
    const void* background = &grid.constTree().background();
    const bool toHalf = grid.saveFloatAsHalf();
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, sample.size(), 64), std::size_t(0),
        [&](const tbb::blocked_range<std::size_t>& r, std::size_t bytes) {
            return bytes + parallel_encoding::encoded(sample, r.begin(), r.end(), compression, background, toHalf).size();
        },
        [](std::size_t a, std::size_t b) { return a + b; });
}

// g wrapped in a ParallelEncodedGrid where it is a FloatGrid or a Vec3SGrid (the surface, density, vel, omega),
// else g itself.
inline openvdb::GridBase::Ptr withParallelEncoding(const openvdb::GridBase::Ptr& g) {
    if (auto f = openvdb::GridBase::grid<openvdb::FloatGrid>(g)) return std::make_shared<ParallelEncodedGrid<openvdb::FloatGrid>>(*f);
    if (auto v = openvdb::GridBase::grid<openvdb::Vec3SGrid>(g)) return std::make_shared<ParallelEncodedGrid<openvdb::Vec3SGrid>>(*v);
    return g;
}

}  // namespace swirl
