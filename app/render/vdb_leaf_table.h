#pragma once

// The leaves of a float grid in a flat table with their face neighbours, for the passes over a narrow band that
// read a voxel's six neighbours (app/render/redistance.cpp, app/render/level_set_pieces.cpp). Internal to
// app/output. The table holds pointers into the tree: it is valid while the tree's topology does not change.

#include <openvdb/openvdb.h>

#include <algorithm>
#include <array>
#include <utility>
#include <vector>

namespace swirl::vdb_leaves {

using Leaf = openvdb::FloatTree::LeafNodeType;
constexpr int kLeafVoxels = int(Leaf::SIZE);  // 8³, offset = x·64 + y·8 + z (OpenVDB's coordToOffset)

// The leaves in the tree's order and, per leaf, the indices of its six face neighbours (−x, +x, −y, +y, −z, +z;
// −1 where there is no leaf).
struct LeafTable {
    std::vector<Leaf*> leaves;
    // Each leaf's value buffer (leaves[l]->buffer().data()): the passes read their neighbours' values from this
    // flat table, as going through each scattered leaf node costs a cache miss more per leaf.
    std::vector<float*> data;
    std::vector<std::array<int, 6>> next;
    std::vector<std::pair<openvdb::Coord, int>> byOrigin;  // sorted

    // The index of the leaf holding voxel ijk, or −1.
    int find(const openvdb::Coord& ijk) const {
        const openvdb::Coord o = ijk & ~(Leaf::DIM - 1);
        auto it = std::lower_bound(byOrigin.begin(), byOrigin.end(), std::make_pair(o, -1));
        return it != byOrigin.end() && it->first == o ? it->second : -1;
    }
};

inline LeafTable leafTable(openvdb::FloatTree& tree) {
    LeafTable t;
    for (auto leaf = tree.beginLeaf(); leaf; ++leaf) t.leaves.push_back(leaf.getLeaf());
    t.data.resize(t.leaves.size());
    for (std::size_t l = 0; l < t.leaves.size(); ++l) t.data[l] = t.leaves[l]->buffer().data();
    t.byOrigin.resize(t.leaves.size());
    for (std::size_t l = 0; l < t.leaves.size(); ++l) t.byOrigin[l] = {t.leaves[l]->origin(), int(l)};
    std::sort(t.byOrigin.begin(), t.byOrigin.end());
    const int d = int(Leaf::DIM);
    const openvdb::Coord step[6] = {{-d, 0, 0}, {d, 0, 0}, {0, -d, 0}, {0, d, 0}, {0, 0, -d}, {0, 0, d}};
    t.next.resize(t.leaves.size());
    for (std::size_t l = 0; l < t.leaves.size(); ++l)
        for (int k = 0; k < 6; ++k) t.next[l][std::size_t(k)] = t.find(t.leaves[l]->origin() + step[k]);
    return t;
}

constexpr int kOffsetStride[3] = {64, 8, 1};  // a voxel's offset step along x, y, z inside a leaf

// The offsets of the 64 voxels on a leaf's face k (−x, +x, −y, +y, −z, +z); the voxel beside offset i in the face
// neighbour's leaf is i ∓ 7 · kOffsetStride[k / 2] (− for the + faces).
inline std::array<int, 64> faceOffsets(int k) {
    std::array<int, 64> out{};
    const int axis = k >> 1, c = (k & 1) ? 7 : 0, u = (axis + 1) % 3, v = (axis + 2) % 3;
    int n = 0;
    for (int a = 0; a < 8; ++a)
        for (int b = 0; b < 8; ++b)
            out[std::size_t(n++)] = c * kOffsetStride[axis] + a * kOffsetStride[u] + b * kOffsetStride[v];
    return out;
}

// The global index (leaf · 512 + offset) of the face neighbour of voxel `i` of leaf `l` in direction k, or −1.
inline int neighbour(const LeafTable& t, int l, int i, int k) {
    const int s = kOffsetStride[k >> 1], c = (i / s) & 7;
    const bool up = k & 1;
    if (up ? c < 7 : c > 0) return l * kLeafVoxels + i + (up ? s : -s);  // in the same leaf
    const int next = t.next[std::size_t(l)][std::size_t(k)];
    return next < 0 ? -1 : next * kLeafVoxels + i + (up ? -7 * s : 7 * s);
}

}  // namespace swirl::vdb_leaves
