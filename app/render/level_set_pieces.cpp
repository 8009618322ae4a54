#include "app/render/level_set_pieces.h"

#include <tbb/parallel_for.h>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace swirl {

using namespace vdb_leaves;

namespace {

// Union–find whose root is the least member, so the labels do not depend on the order of the unions; over a
// random-access container of indices (all the leaves' components and the tiles).
template <class Parents>
struct DisjointSets {
    using Index = typename Parents::value_type;
    Parents parent;
    Index find(Index x) {
        while (parent[std::size_t(x)] != x) x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
        return x;
    }
    void unite(Index a, Index b) {
        a = find(a), b = find(b);
        if (a < b) parent[std::size_t(b)] = a;
        if (b < a) parent[std::size_t(a)] = b;
    }
};

// The edge (voxels) of a tile at tree depth d of OpenVDB's default 5-4-3 tree: root tiles, then the two levels of
// internal nodes.
using Internal1 = openvdb::FloatTree::RootNodeType::ChildNodeType;
using Internal2 = Internal1::ChildNodeType;
constexpr int kTileDim[3] = {int(Internal1::DIM), int(Internal2::DIM), int(Leaf::DIM)};

// Components of φ < 0 inside one leaf (face neighbours), numbered from 0 in voxel order; kNone where φ ≥ 0.
// Returns the count. As bits (word x holds (y, z) at bit 8y + z): each component grows from the least voxel not yet
// taken, one face step at a time within the negative voxels, so the components come in the order of their least
// voxels.
std::uint32_t labelLeaf(const Leaf& leaf, std::uint32_t* label, LeafMask& negative) {
    using Word = LeafMask::Word;
    const float* phi = leaf.buffer().data();
    negative = voxelsWhere([&](int i) { return phi[i] < 0; });
    LeafMask left = negative;
    std::fill(label, label + kLeafVoxels, LevelSetPieces::kNone);
    std::uint32_t n = 0;
    for (openvdb::Index first = left.findFirstOn(); first < LeafMask::SIZE; first = left.findFirstOn(), ++n) {
        LeafMask part;
        part.setOn(first);  // the least voxel left
        for (LeafMask grown = part;; part = grown) {  // one face step at a time until it stops growing
            grown = faceDilationInLeaf(part) & negative;
            if (grown == part) break;
        }
        left &= !part;
        for (openvdb::Index x = 0; x < 8; ++x)
            for (Word w = part.getWord<Word>(x); w; w &= w - 1) label[x * 64 + std::size_t(__builtin_ctzll(w))] = n;
    }
    return n;
}

}  // namespace

LevelSetPieces::LevelSetPieces(openvdb::FloatGrid& grid) : grid_(grid), table_(leafTable(grid.tree())) {
    labelBand(labelInside());
}

// Components within each leaf first (in parallel), then one union–find over those and the negative tiles:
// leaf faces against the neighbouring leaf or tile, tile faces against the neighbouring tiles.
std::vector<LeafMask> LevelSetPieces::labelInside() {
    const std::size_t L = table_.leaves.size();
    labels_.reset(new std::uint32_t[L * kLeafVoxels]);
    std::vector<std::uint32_t> base(L + 1, 0);
    std::vector<LeafMask> inside(L);
    tbb::parallel_for(std::size_t(0), L, [&](std::size_t l) { base[l + 1] = labelLeaf(*table_.leaves[l], &labels_[l * kLeafVoxels], inside[l]); });
    std::partial_sum(base.begin(), base.end(), base.begin());
    std::vector<openvdb::CoordBBox> tileBoxes;
    auto tile = grid_.tree().cbeginValueAll();
    tile.setMaxDepth(openvdb::FloatTree::ValueAllCIter::LEAF_DEPTH - 1);
    for (; tile; ++tile) {
        if (!(*tile < 0)) continue;
        openvdb::CoordBBox box;
        tile.getBoundingBox(box);
        tiles_.push_back({{int(tile.getDepth()), box.min()}, std::uint32_t(base[L] + tileBoxes.size())});
        tileBoxes.push_back(box);
    }
    std::sort(tiles_.begin(), tiles_.end());
    DisjointSets<std::vector<std::uint32_t>> sets{std::vector<std::uint32_t>(base[L] + tileBoxes.size())};
    std::iota(sets.parent.begin(), sets.parent.end(), 0u);
    const int d = int(Leaf::DIM);
    const openvdb::Coord step[6] = {{-1, 0, 0}, {d, 0, 0}, {0, -1, 0}, {0, d, 0}, {0, 0, -1}, {0, 0, d}};
    // The components that touch across each leaf's faces, found in parallel (each pair of leaves once, from the
    // lower one; a face without a leaf beside it against the tile there); the unions then run over them in leaf
    // order, although their result does not depend on it.
    std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> touching(L);
    tbb::parallel_for(std::size_t(0), L, [&](std::size_t l) {
        for (int k = 0; k < 6; ++k) {
            const int next = table_.next[l][std::size_t(k)];
            if (next >= 0 && !(k & 1)) continue;
            // Only the face's voxel pairs inside on both sides join components; a face with none is left out
            // before its tile lookup or its neighbour's labels are read.
            const int shift = 7 * kOffsetStride[k >> 1];
            const std::array<int, 64> face = faceOffsets(k);
            auto insideOnBothSides = [&](int i) {
                return inside[l].isOn(openvdb::Index(i)) && (next < 0 || inside[std::size_t(next)].isOn(openvdb::Index(i - shift)));
            };
            if (std::none_of(face.begin(), face.end(), insideOnBothSides)) continue;
            const std::uint32_t t = next < 0 ? tileAt(table_.leaves[l]->origin() + step[k]) : kNone;
            if (next < 0 && t == kNone) continue;
            std::uint32_t lastA = kNone, lastB = kNone;  // most of a face's 64 voxel pairs join the same two components
            for (int i : face) {
                if (!insideOnBothSides(i)) continue;
                const std::uint32_t a = labels_[l * kLeafVoxels + std::size_t(i)];
                const std::uint32_t b = next < 0 ? t : labels_[std::size_t(next) * kLeafVoxels + std::size_t(i - shift)];
                if (b == kNone || (a == lastA && b == lastB)) continue;
                lastA = a, lastB = b;
                touching[l].push_back({std::uint32_t(base[l]) + a, next < 0 ? b : std::uint32_t(base[std::size_t(next)]) + b});
            }
        }
    });
    for (const auto& pairs : touching)
        for (const auto& [a, b] : pairs) sets.unite(a, b);
    for (std::size_t t = 0; t < tileBoxes.size(); ++t) {  // tiles against the tiles beside them, sampled per 8³ block
        const openvdb::CoordBBox& box = tileBoxes[t];
        for (int axis = 0; axis < 3; ++axis)
            for (int side = 0; side < 2; ++side) {
                openvdb::Coord c = box.min();
                c[axis] = side ? box.max()[axis] + 1 : box.min()[axis] - 1;
                const int u = (axis + 1) % 3, v = (axis + 2) % 3;
                for (int a = box.min()[u]; a <= box.max()[u]; a += d)
                    for (int b = box.min()[v]; b <= box.max()[v]; b += d) {
                        c[u] = a, c[v] = b;
                        const std::uint32_t other = table_.find(c) < 0 ? tileAt(c) : kNone;
                        if (other != kNone) sets.unite(std::uint32_t(base[L] + t), other);
                    }
            }
    }
    // Compact labels in the order of the least member of each piece.
    std::vector<std::uint32_t> labelOf(sets.parent.size());
    for (std::uint32_t x = 0; x < labelOf.size(); ++x) labelOf[x] = sets.find(x) == x ? std::uint32_t(count_++) : labelOf[sets.find(x)];
    tbb::parallel_for(std::size_t(0), L, [&](std::size_t l) {
        for (int i = 0; i < kLeafVoxels; ++i) {
            std::uint32_t& x = labels_[l * kLeafVoxels + std::size_t(i)];
            if (x != kNone) x = labelOf[base[l] + x];
        }
    });
    for (auto& entry : tiles_) entry.second = labelOf[entry.second];
    return inside;
}

namespace {

// The band's steps outwards (labelBand), 2 bits per voxel, 16 per row of 8 along z: the step modulo 3 (0 for the
// voxels labelled inside, k mod 3 for an active voxel first reached k face steps out through active voxels), 3
// where no step reaches. Face neighbours both reached lie at most one step apart, so n is one step nearer the
// inside than v exactly when its phase is v's minus one, modulo 3: a quarter of the bytes of the steps themselves.
using Phases = std::vector<std::uint16_t>;  // per leaf, per row q = x·8 + y
constexpr std::uint16_t kUnreachedRow = 0xffff;
// A row's 8 bits (bit z) spread to its 2-bit fields (bit 2z), from a table; times a value 0–3 that fills the fields.
constexpr std::array<std::uint16_t, 256> kSpread = [] {
    std::array<std::uint16_t, 256> t{};
    for (unsigned b = 0; b < 256; ++b)
        for (unsigned z = 0; z < 8; ++z) t[b] = std::uint16_t(t[b] | ((b >> z) & 1u) << (2 * z));
    return t;
}();
inline std::uint16_t spread(unsigned bits, unsigned value) { return std::uint16_t(kSpread[bits] * value); }
inline int phaseAt(const Phases& phases, int n) { return phases[std::size_t(n >> 3)] >> (2 * (n & 7)) & 3; }
// While the band is labelled, a band voxel's label holds its choice (the direction, 0–5, to the neighbour whose
// label it takes) as kChoice + direction.
constexpr std::uint32_t kChoice = 0xfffffff0u;

// Each band voxel of leaf l (`band`: its voxels reached in one step or more) chooses, among its face neighbours one
// step nearer the inside, the one with the least |φ| (the first of −x, +x, −y, +y, −z, +z on a tie), and stores
// kChoice + its direction in its label. With AVX-512 a row of 8 voxels along z at once: along x and y a row's
// neighbours are one row of 8 (in this leaf or the next); along z the row shifted by one, its end voxel from the
// next leaf.
void chooseNeighbours(const LeafTable& t, const Phases& phases, std::uint32_t* labels, std::size_t l, const LeafMask& band) {
    std::uint32_t* own = labels + l * kLeafVoxels;
#if defined(__AVX512F__) && defined(__AVX512VL__)
    const __m256i fields = _mm256_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14), three = _mm256_set1_epi32(3);
    auto phasesOf = [&](int leaf, int row) {
        return _mm256_and_si256(_mm256_srlv_epi32(_mm256_set1_epi32(phases[std::size_t(leaf) * 64 + std::size_t(row)]), fields), three);
    };
    auto phiOf = [&](int leaf, int row) { return _mm256_loadu_ps(t.data[std::size_t(leaf)] + row * 8); };
    const __m256 absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    for (int q = 0; q < 64; ++q) {
        const __mmask8 want = band.getWord<std::uint8_t>(openvdb::Index(q));
        if (want == 0) continue;
        const __m256i ownPhases = phasesOf(int(l), q);
        // The phase one step nearer: own − 1 modulo 3 (own + 2, less 3 where that reaches 3).
        const __m256i plus2 = _mm256_add_epi32(ownPhases, _mm256_set1_epi32(2));
        const __m256i nearerPhase = _mm256_mask_sub_epi32(plus2, _mm256_cmpge_epi32_mask(plus2, three), plus2, three);
        const __m256 ownPhi = phiOf(int(l), q);
        __m256 closest = _mm256_set1_ps(std::numeric_limits<float>::max());
        __m256i best = _mm256_setzero_si256();
        auto consider = [&](int direction, __m256i phase, __m256 phi) {
            const __mmask8 nearer = _mm256_cmpeq_epi32_mask(phase, nearerPhase);
            const __m256 a = _mm256_and_ps(phi, absMask);
            const __mmask8 better = nearer & _mm256_cmp_ps_mask(a, closest, _CMP_LT_OQ);
            closest = _mm256_mask_blend_ps(better, closest, a);
            best = _mm256_mask_blend_epi32(better, best, _mm256_set1_epi32(direction));
        };
        for (int k = 0; k < 4; ++k) {  // along x and y: the neighbouring row, if there is one
            const auto [leaf, row] = rowBeside(t.next, l, q, k);
            if (leaf >= 0) consider(k, phasesOf(leaf, row), phiOf(leaf, row));
        }
        // Along z: this row shifted by one voxel, the voxel beyond the leaf's face from the next leaf (or none).
        for (int up = 0; up < 2; ++up) {
            const int next = t.next[l][std::size_t(4 + up)];
            const int edge = up ? 7 : 0, from = up ? 0 : 7;  // the lane fed by the next leaf, and its voxel there
            const int edgePhase = next < 0 ? 3 : phaseAt(phases, next * kLeafVoxels + q * 8 + from);
            const float edgePhi = next < 0 ? 0.f : t.data[std::size_t(next)][q * 8 + from];
            const __m256i shift = up ? _mm256_setr_epi32(1, 2, 3, 4, 5, 6, 7, 7) : _mm256_setr_epi32(0, 0, 1, 2, 3, 4, 5, 6);
            const __mmask8 lane = __mmask8(1u << edge);
            consider(4 + up, _mm256_mask_blend_epi32(lane, _mm256_permutevar8x32_epi32(ownPhases, shift), _mm256_set1_epi32(edgePhase)),
                     _mm256_mask_blend_ps(lane, _mm256_permutevar8x32_ps(ownPhi, shift), _mm256_set1_ps(edgePhi)));
        }
        _mm256_mask_storeu_epi32(own + q * 8, want, _mm256_add_epi32(best, _mm256_set1_epi32(int(kChoice))));
    }
#else
    for (auto on = band.beginOn(); on; ++on) {
        const int i = int(on.pos()), v = int(l) * kLeafVoxels + i;
        const int nearerPhase = (phaseAt(phases, v) + 2) % 3;
        float closest = std::numeric_limits<float>::max();
        int choice = 0;
        for (int k = 0; k < 6; ++k) {
            const int n = neighbour(t, int(l), i, k);
            if (n < 0 || phaseAt(phases, n) != nearerPhase) continue;
            const float a = std::abs(t.data[std::size_t(n / kLeafVoxels)][n % kLeafVoxels]);
            if (a < closest) closest = a, choice = k;
        }
        own[i] = kChoice + std::uint32_t(choice);
    }
#endif
}

}  // namespace

// In three passes over the band, the labels of a pass per step outwards that takes, for each voxel reached, the
// label of its labelled neighbour with the least |φ| (Jacobi: a pass reads only the labels of earlier passes):
// 1. the steps, as bits a pass per step (the voxels reached in step k border one reached in step k − 1, and no
//    earlier one, else they would have been reached then; so the neighbours labelled when a voxel is reached are
//    those one step nearer the inside);
// 2. each band voxel's choice among those neighbours, from |φ| (chooseNeighbours);
// 3. each band voxel's label, by following the choices to the inside. A label read there is either a choice or a
//    final label, both of which lead to the same end, so the leaves resolve in parallel (relaxed atomic loads and
//    stores, as a neighbouring leaf may be writing the labels being read).
// φ and the labels are read once, where a pass per step read both around every voxel it reached.
void LevelSetPieces::labelBand(std::vector<LeafMask> inside) {
    if (count_ >= kChoice) throw std::length_error("LevelSetPieces: more pieces than labels");
    const std::size_t L = table_.leaves.size();
    Phases phases(L * 64);
    // Active and not reached; reached in the last step (first: the labelled voxels, those inside); in the band.
    std::vector<LeafMask> pending(L), fresh = std::move(inside), next(L), band(L);
    tbb::parallel_for(std::size_t(0), L, [&](std::size_t l) {
        for (int q = 0; q < 64; ++q)  // inside: phase 0; the rest unreached
            phases[l * 64 + std::size_t(q)] = std::uint16_t(kUnreachedRow & ~spread(fresh[l].getWord<std::uint8_t>(openvdb::Index(q)), 3));
        pending[l] = table_.leaves[l]->getValueMask() & !fresh[l];
    });
    std::size_t steps = 0;  // taken
    for (unsigned k = 1;; ++k) {
        std::atomic<bool> any{false};
        tbb::parallel_for(std::size_t(0), L, [&](std::size_t l) {
            next[l].setOff();
            if (pending[l].isOff()) return;
            next[l] = pending[l] & faceDilation(table_.next, fresh, l);
            if (next[l].isOff()) return;
            pending[l] &= !next[l];
            band[l] |= next[l];
            for (int q = 0; q < 64; ++q) {
                const unsigned reached = next[l].getWord<std::uint8_t>(openvdb::Index(q));
                if (!reached) continue;
                std::uint16_t& row = phases[l * 64 + std::size_t(q)];
                row = std::uint16_t((row & ~spread(reached, 3)) | spread(reached, k % 3));
            }
            any.store(true, std::memory_order_relaxed);
        });
        fresh.swap(next);
        if (!any) break;
        steps = k;
    }
    tbb::parallel_for(std::size_t(0), L, [&](std::size_t l) {
        if (!band[l].isOff()) chooseNeighbours(table_, phases, labels_.get(), l, band[l]);
    });
    Phases().swap(phases);
    std::uint32_t* labels = labels_.get();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, L, 64), [&](const tbb::blocked_range<std::size_t>& r) {
        std::vector<int> path(steps);  // a chain of choices is at most one per step
        for (std::size_t l = r.begin(); l != r.end(); ++l)
            for (auto on = band[l].beginOn(); on; ++on) {
                int u = int(l) * kLeafVoxels + int(on.pos());
                std::size_t n = 0;
                std::uint32_t label = __atomic_load_n(&labels[u], __ATOMIC_RELAXED);
                while (label >= kChoice && label != kNone) {
                    path[n++] = u;
                    u = neighbour(table_, u / kLeafVoxels, u % kLeafVoxels, int(label - kChoice));
                    label = __atomic_load_n(&labels[u], __ATOMIC_RELAXED);
                }
                for (std::size_t j = 0; j < n; ++j) __atomic_store_n(&labels[path[j]], label, __ATOMIC_RELAXED);
            }
    });
}

std::uint32_t LevelSetPieces::tileAt(const openvdb::Coord& ijk) const {
    const openvdb::FloatTree& tree = grid_.tree();
    return tileAt(ijk, tree.getValueDepth(ijk), tree.getValue(ijk));
}

std::uint32_t LevelSetPieces::tileAt(const openvdb::Coord& ijk, int d, float value) const {
    if (d < 0 || d > 2 || !(value < 0)) return kNone;
    const auto key = std::make_pair(d, ijk & ~(kTileDim[d] - 1));
    auto it = std::lower_bound(tiles_.begin(), tiles_.end(), std::make_pair(key, std::uint32_t(0)));
    return it != tiles_.end() && it->first == key ? it->second : kNone;
}

std::uint32_t LevelSetPieces::pieceAt(const openvdb::Coord& ijk) const {
    const int l = table_.find(ijk);
    return l >= 0 ? labels_[std::size_t(l) * kLeafVoxels + Leaf::coordToOffset(ijk)] : tileAt(ijk);
}

std::uint32_t LevelSetPieces::Lookup::operator()(const openvdb::Coord& ijk) {
    const openvdb::Coord origin = ijk & ~(Leaf::DIM - 1);
    if (origin != leafOrigin_) {
        leafOrigin_ = origin;
        leaf_ = acc_.probeConstLeaf(ijk) ? pieces_.table_.find(ijk) : -1;
    }
    if (leaf_ >= 0) return pieces_.labels_[std::size_t(leaf_) * kLeafVoxels + Leaf::coordToOffset(ijk)];
    return pieces_.tileAt(ijk, acc_.getValueDepth(ijk), acc_.getValue(ijk));
}

namespace {

// LevelSetMeasure's smeared Dirac δ of half width ε = 1.5 voxels at x (voxels, |x| ≤ ε): (1 + cos(πx/ε)) / 2ε, as
// cos²(u) / ε, u = πx / 2ε, with cos u from its Taylor series to u²² (|u| ≤ π/2: the next term is below 2e-17; δ
// within 3e-16 of libm's cos form), by Horner's rule; the AVX-512 form takes 8 voxels at once. libm's cos per voxel
// was a third of the measures' time (docs/performance.md).
constexpr double kDeltaHalfWidth = 1.5;
constexpr int kCosTerms = 12;
constexpr std::array<double, kCosTerms> cosineSeries() {
    std::array<double, kCosTerms> c{};
    double f = 1;  // (2k)!
    for (int k = 0; k < kCosTerms; ++k) {
        if (k > 0) f *= double(2 * k - 1) * double(2 * k);
        c[std::size_t(k)] = (k % 2 ? -1 : 1) / f;
    }
    return c;
}
constexpr std::array<double, kCosTerms> kCos = cosineSeries();
constexpr double kDeltaPhase = openvdb::math::pi<double>() / (2 * kDeltaHalfWidth);

inline double smearedDelta(double x) {
    const double u = kDeltaPhase * x, u2 = u * u;
    double c = kCos[kCosTerms - 1];
    for (int k = kCosTerms - 2; k >= 0; --k) c = c * u2 + kCos[std::size_t(k)];
    return c * c / kDeltaHalfWidth;
}

#if defined(__AVX512F__)
inline __m512d smearedDelta(__m512d x) {
    const __m512d u = _mm512_mul_pd(_mm512_set1_pd(kDeltaPhase), x), u2 = _mm512_mul_pd(u, u);
    __m512d c = _mm512_set1_pd(kCos[kCosTerms - 1]);
    for (int k = kCosTerms - 2; k >= 0; --k) c = _mm512_fmadd_pd(c, u2, _mm512_set1_pd(kCos[std::size_t(k)]));
    return _mm512_div_pd(_mm512_mul_pd(c, c), _mm512_set1_pd(kDeltaHalfWidth));
}
#endif

}  // namespace

std::vector<LevelSetPieces::Measure> LevelSetPieces::measure(const std::vector<std::uint8_t>* only) const {
    const std::size_t L = table_.leaves.size();
    const double dx = grid_.voxelSize()[0];
    std::vector<std::vector<std::pair<std::uint32_t, Measure>>> perLeaf(L);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, L, 16), [&](const tbb::blocked_range<std::size_t>& r) {
        auto acc = grid_.getConstAccessor();
        for (std::size_t l = r.begin(); l != r.end(); ++l) {
            const Leaf& leaf = *table_.leaves[l];
            const float* phi = table_.data[l];
            // Voxel i's share: δ(φ/dx) |∇φ| and δ(φ/dx) (x · ∇φ), x in voxels, with the gradient g from central
            // differences, g_a = (φ(i + e_a) − φ(i − e_a)) / 2dx.
            auto& sums = perLeaf[l];
            auto add = [&](std::uint32_t label, double dd, double xg, double g2) {
                if (sums.empty() || sums.back().first != label) {
                    auto it = std::find_if(sums.begin(), sums.end(), [&](const auto& s) { return s.first == label; });
                    if (it == sums.end()) sums.push_back({label, Measure{}});
                    else std::iter_swap(it, sums.end() - 1);
                }
                sums.back().second.area += dd * std::sqrt(g2);
                sums.back().second.volume += dd * xg;
            };
#if defined(__AVX512F__) && defined(__AVX512VL__)
            // A row of 8 voxels along z at a time; the six neighbouring rows from the leaf buffers, the tree only
            // where there is no leaf (a tile or the background), so the values are those the accessor gives.
            const openvdb::Coord o = leaf.origin();
            auto neighbourRow = [&](int q, int k, float* out) {
                const int x = q >> 3, y = q & 7, axis = k >> 1;
                const bool up = k & 1;
                const openvdb::Coord step(axis == 0 ? (up ? 1 : -1) : 0, axis == 1 ? (up ? 1 : -1) : 0, axis == 2 ? (up ? 1 : -1) : 0);
                if (axis < 2) {
                    const auto [n, row] = rowBeside(table_.next, l, q, k);
                    if (n >= 0) std::copy_n(table_.data[std::size_t(n)] + row * 8, 8, out);
                    else
                        for (int z = 0; z < 8; ++z) out[z] = acc.getValue(o + openvdb::Coord(x, y, z) + step);
                    return;
                }
                const int edge = up ? 7 : 0, from = up ? 0 : 7;  // the lane beyond the leaf's face, its voxel there
                for (int z = 0; z < 8; ++z)
                    if (z != edge) out[z] = phi[q * 8 + z + (up ? 1 : -1)];
                const int n = table_.next[l][std::size_t(k)];
                out[edge] = n >= 0 ? table_.data[std::size_t(n)][q * 8 + from] : acc.getValue(o + openvdb::Coord(x, y, edge) + step);
            };
            const __m512d vdx = _mm512_set1_pd(dx), twoDx = _mm512_set1_pd(dx + dx);
            const __m512d lanes = _mm512_set_pd(7, 6, 5, 4, 3, 2, 1, 0);
            for (int q = 0; q < 64; ++q) {
                const int on = leaf.getValueMask().getWord<std::uint8_t>(openvdb::Index(q));
                if (on == 0) continue;
                const std::uint32_t* label = &labels_[l * kLeafVoxels + std::size_t(q) * 8];
                const __mmask8 labelled = _mm256_cmpneq_epi32_mask(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(label)),
                                                                   _mm256_set1_epi32(int(kNone)));
                const __m512d x = _mm512_div_pd(widen(_mm256_loadu_ps(phi + q * 8)), vdx);
                __mmask8 take = __mmask8(on) & labelled & _mm512_cmp_pd_mask(_mm512_abs_pd(x), _mm512_set1_pd(kDeltaHalfWidth), _CMP_LE_OQ);
                if (only)
                    for (int z = 0; z < 8; ++z)
                        if ((take >> z & 1) && !(*only)[label[z]]) take = __mmask8(take & ~(1u << z));
                if (take == 0) continue;
                const __m512d c[3] = {_mm512_set1_pd(o.x() + (q >> 3)), _mm512_set1_pd(o.y() + (q & 7)),
                                      _mm512_add_pd(_mm512_set1_pd(o.z()), lanes)};
                __m512d xg = _mm512_setzero_pd(), g2 = _mm512_setzero_pd();
                for (int a = 0; a < 3; ++a) {
                    float below[8], above[8];
                    neighbourRow(q, 2 * a, below), neighbourRow(q, 2 * a + 1, above);
                    const __m512d g = _mm512_div_pd(_mm512_sub_pd(widen(_mm256_loadu_ps(above)),
                                                                  widen(_mm256_loadu_ps(below))), twoDx);
                    xg = _mm512_fmadd_pd(g, c[a], xg), g2 = _mm512_fmadd_pd(g, g, g2);
                }
                alignas(64) double dds[8], xgs[8], g2s[8];
                _mm512_store_pd(dds, smearedDelta(x)), _mm512_store_pd(xgs, xg), _mm512_store_pd(g2s, g2);
                for (int z = 0; z < 8; ++z)
                    if (take >> z & 1) add(label[z], dds[z], xgs[z], g2s[z]);
            }
#else
            const auto phiBeside = [&](int i, const openvdb::Coord& c, int k) {
                const int n = neighbour(table_, int(l), i, k);
                if (n >= 0) return table_.data[std::size_t(n / kLeafVoxels)][n % kLeafVoxels];
                openvdb::Coord b = c;
                b[k >> 1] += (k & 1) ? 1 : -1;
                return acc.getValue(b);
            };
            for (auto on = leaf.getValueMask().beginOn(); on; ++on) {
                const int i = int(on.pos());
                const std::uint32_t label = labels_[l * kLeafVoxels + std::size_t(i)];
                const double x = phi[i] / dx;
                if (label == kNone || std::abs(x) > kDeltaHalfWidth || (only && !(*only)[label])) continue;
                const openvdb::Coord c = leaf.offsetToGlobalCoord(openvdb::Index(i));
                double xg = 0, g2 = 0;
                for (int a = 0; a < 3; ++a) {
                    const double g = (double(phiBeside(i, c, 2 * a + 1)) - double(phiBeside(i, c, 2 * a))) / (2 * dx);
                    xg += g * c[a], g2 += g * g;
                }
                add(label, smearedDelta(x), xg, g2);
            }
#endif
        }
    });
    std::vector<Measure> out(count_);
    for (const auto& sums : perLeaf)
        for (const auto& [label, m] : sums) out[label].area += m.area, out[label].volume += m.volume;
    for (Measure& m : out) m.area *= dx * dx, m.volume *= dx * dx * dx / 3;
    return out;
}

}  // namespace swirl
