#pragma once

// The leaves of a float grid in a flat table with their face neighbours, for the passes over a narrow band that
// read a voxel's six neighbours (app/render/redistance.cpp, app/render/level_set_pieces.cpp). Internal to
// app/output. The table holds pointers into the tree: it is valid while the tree's topology does not change.

#include <openvdb/openvdb.h>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cstdint>
#include <array>
#include <utility>
#include <vector>

namespace swirl::vdb_leaves {

using Leaf = openvdb::FloatTree::LeafNodeType;
constexpr int kLeafVoxels = int(Leaf::SIZE);  // 8³, offset = x·64 + y·8 + z (OpenVDB's coordToOffset)

using LeafMask = openvdb::util::NodeMask<3>;  // a leaf's voxels as bits: word x holds (y, z) at bit 8y + z
using FaceNeighbours = std::vector<std::array<int, 6>>;  // per leaf: −x, +x, −y, +y, −z, +z (−1 where none)
using LeafOrigins = std::vector<std::pair<openvdb::Coord, int>>;  // (origin, leaf index), sorted

// The index of the leaf of `byOrigin` holding voxel ijk, or −1.
inline int findLeaf(const LeafOrigins& byOrigin, const openvdb::Coord& ijk) {
    const openvdb::Coord o = ijk & ~(Leaf::DIM - 1);
    auto it = std::lower_bound(byOrigin.begin(), byOrigin.end(), std::make_pair(o, -1));
    return it != byOrigin.end() && it->first == o ? it->second : -1;
}

// Each leaf's six face neighbours, from the leaves' origins (any leaf type of 8³ voxels). The origins shifted by one
// step keep their sorted order, so each direction is one merge of the sorted list against itself shifted: a
// binary search per leaf and direction (a cache miss per step of it) took 20–25 ms of a splash frame's 55,000 leaves.
template <class LeafT>
void faceNeighbours(const std::vector<LeafT*>& leaves, LeafOrigins& byOrigin, FaceNeighbours& next) {
    byOrigin.resize(leaves.size());
    for (std::size_t l = 0; l < leaves.size(); ++l) byOrigin[l] = {leaves[l]->origin(), int(l)};
    std::sort(byOrigin.begin(), byOrigin.end());
    const int d = int(Leaf::DIM);
    const openvdb::Coord step[6] = {{-d, 0, 0}, {d, 0, 0}, {0, -d, 0}, {0, d, 0}, {0, 0, -d}, {0, 0, d}};
    next.resize(leaves.size());
    for (int k = 0; k < 6; ++k) {
        std::size_t at = 0;
        for (const auto& [origin, l] : byOrigin) {
            const openvdb::Coord want = origin + step[k];
            while (at < byOrigin.size() && byOrigin[at].first < want) ++at;
            next[std::size_t(l)][std::size_t(k)] = at < byOrigin.size() && byOrigin[at].first == want ? byOrigin[at].second : -1;
        }
    }
}

// The leaves in the tree's order and, per leaf, the indices of its six face neighbours.
struct LeafTable {
    std::vector<Leaf*> leaves;
    // Each leaf's value buffer (leaves[l]->buffer().data()): the passes read their neighbours' values from this
    // flat table, as going through each scattered leaf node costs a cache miss more per leaf.
    std::vector<float*> data;
    FaceNeighbours next;
    LeafOrigins byOrigin;

    // The index of the leaf holding voxel ijk, or −1.
    int find(const openvdb::Coord& ijk) const { return findLeaf(byOrigin, ijk); }
};

inline LeafTable leafTable(openvdb::FloatTree& tree) {
    LeafTable t;
    for (auto leaf = tree.beginLeaf(); leaf; ++leaf) t.leaves.push_back(leaf.getLeaf());
    t.data.resize(t.leaves.size());
    for (std::size_t l = 0; l < t.leaves.size(); ++l) t.data[l] = t.leaves[l]->buffer().data();
    faceNeighbours(t.leaves, t.byOrigin, t.next);
    return t;
}

// Bits of a LeafMask word (one x: bit 8y + z): all but z = 0, all but z = 7, only z = 0.
constexpr LeafMask::Word kNotZ0 = 0xFEFEFEFEFEFEFEFEull, kNotZ7 = 0x7F7F7F7F7F7F7F7Full, kZ0 = 0x0101010101010101ull;

// The voxels of `f` and their face neighbours inside the same leaf.
inline LeafMask faceDilationInLeaf(const LeafMask& f) {
    using Word = LeafMask::Word;
    LeafMask d;
    for (openvdb::Index x = 0; x < 8; ++x) {
        const Word w = f.getWord<Word>(x);
        Word out = w | ((w << 1) & kNotZ0) | ((w >> 1) & kNotZ7) | (w << 8) | (w >> 8);
        if (x > 0) out |= f.getWord<Word>(x - 1);
        if (x < 7) out |= f.getWord<Word>(x + 1);
        d.getWord<Word>(x) = out;
    }
    return d;
}

// The voxels of leaf l beside those of `from` along `axis` (0, 1, 2: x, y, z), and those voxels; the six
// face-adjacent leaves' voxels included.
inline LeafMask axisDilation(const FaceNeighbours& next, const std::vector<LeafMask>& from, std::size_t l, int axis) {
    using Word = LeafMask::Word;
    const LeafMask& f = from[l];
    const int below = next[l][std::size_t(2 * axis)], above = next[l][std::size_t(2 * axis + 1)];
    const LeafMask* lo = below < 0 ? nullptr : &from[std::size_t(below)];
    const LeafMask* hi = above < 0 ? nullptr : &from[std::size_t(above)];
    LeafMask d;
    for (openvdb::Index x = 0; x < 8; ++x) {
        const Word w = f.getWord<Word>(x);
        Word out = w;
        if (axis == 0) {
            if (x > 0) out |= f.getWord<Word>(x - 1);
            else if (lo) out |= lo->getWord<Word>(7);
            if (x < 7) out |= f.getWord<Word>(x + 1);
            else if (hi) out |= hi->getWord<Word>(0);
        } else if (axis == 1) {
            out |= (w << 8) | (w >> 8);
            if (lo) out |= lo->getWord<Word>(x) >> 56;  // its row y = 7 beside our y = 0
            if (hi) out |= hi->getWord<Word>(x) << 56;  // its row y = 0 beside our y = 7
        } else {
            out |= ((w << 1) & kNotZ0) | ((w >> 1) & kNotZ7);
            if (lo) out |= (lo->getWord<Word>(x) >> 7) & kZ0;  // its z = 7 beside our z = 0
            if (hi) out |= (hi->getWord<Word>(x) & kZ0) << 7;  // its z = 0 beside our z = 7
        }
        d.getWord<Word>(x) = out;
    }
    return d;
}

// The voxels of leaf l in `from` or with a face neighbour there (OpenVDB's NN_FACE dilation by one voxel).
inline LeafMask faceDilation(const FaceNeighbours& next, const std::vector<LeafMask>& from, std::size_t l) {
    LeafMask d = axisDilation(next, from, l, 0);
    d |= axisDilation(next, from, l, 1);
    d |= axisDilation(next, from, l, 2);
    return d;
}

#if defined(__AVX512F__)
// A row's 8 floats as doubles: the zero-masked form of _mm512_cvtps_pd (the same values), whose unmasked form
// GCC 12 warns about (its header passes an undefined vector through the conversion's mask).
inline __m512d widen(__m256 x) { return _mm512_maskz_cvtps_pd(__mmask8(0xff), x); }

// Voxels i … i + 15 of a leaf's mask (i a multiple of 16) as a lane mask.
inline __mmask16 sixteenOf(const LeafMask& m, int i) {
    return __mmask16(m.getWord<LeafMask::Word>(openvdb::Index(i >> 6)) >> (i & 63));
}

// `magnitude` (≥ 0) with the sign of v, 16 floats at once: std::copysign's lanes.
inline __m512 withSignOf(__m512 magnitude, __m512 v) {
    return _mm512_or_ps(magnitude, _mm512_and_ps(_mm512_castsi512_ps(_mm512_set1_epi32(std::int32_t(0x80000000u))), v));
}

// The sum of a's 8 lanes in _mm512_reduce_add_pd's order (the halves, then their halves, then the last pair), so
// the same bits, with both halves taken by the zero-masked extract: the unmasked one, in GCC 12's reduction and
// its cast to 256 bits, draws the same warning as widen's.
inline double sumLanes(__m512d a) {
    const __mmask8 all = 0xf;
    const __m256d h = _mm256_add_pd(_mm512_maskz_extractf64x4_pd(all, a, 1), _mm512_maskz_extractf64x4_pd(all, a, 0));
    const __m128d q = _mm_add_pd(_mm256_extractf128_pd(h, 1), _mm256_castpd256_pd128(h));
    return _mm_cvtsd_f64(q) + _mm_cvtsd_f64(_mm_unpackhi_pd(q, q));
}
#endif

// The voxels i of a leaf (offsets 0 … 511) for which in(i) holds, built a word at a time.
template <class Predicate>
LeafMask voxelsWhere(Predicate in) {
    using Word = LeafMask::Word;
    LeafMask m;
    for (openvdb::Index x = 0; x < 8; ++x) {
        Word w = 0;
        for (int b = 0; b < 64; ++b) w |= Word(in(int(x) * 64 + b)) << b;
        m.getWord<Word>(x) = w;
    }
    return m;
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

// The row of 8 voxels along z beside row q (= x·8 + y) of leaf l in direction k (0–3: −x, +x, −y, +y), as (leaf,
// row): in the same leaf, or in the face neighbour (leaf −1 where there is none).
inline std::pair<int, int> rowBeside(const FaceNeighbours& next, std::size_t l, int q, int k) {
    const int x = q >> 3, y = q & 7, axis = k >> 1;
    const bool up = k & 1;
    const int c = axis == 0 ? x : y;
    if (up ? c < 7 : c > 0) return {int(l), q + (up ? 1 : -1) * (axis == 0 ? 8 : 1)};
    return {next[l][std::size_t(k)], axis == 0 ? (up ? 0 : 56) + y : x * 8 + (up ? 0 : 7)};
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
