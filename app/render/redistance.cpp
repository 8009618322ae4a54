#include "app/render/redistance.h"

#include "app/render/vdb_leaf_table.h"

#include <tbb/parallel_for.h>

#if defined(__AVX2__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace swirl {

namespace {

using namespace vdb_leaves;
constexpr float kUnknown = std::numeric_limits<float>::max();

// Godunov's update: the largest x with Σ_a max(0, x − a_a)² = h² (Zhao 2005, eq. 2.4), a sorted first. In float,
// as φ is stored: the double form made a splashing frame's export 10 % slower, for a few float ulps.
inline float godunov(std::array<float, 3> a, float h) {
    if (a[1] < a[0]) std::swap(a[0], a[1]);
    if (a[2] < a[1]) std::swap(a[1], a[2]);
    if (a[1] < a[0]) std::swap(a[0], a[1]);
    const float a1 = a[0], a2 = a[1], a3 = a[2];
    float x = a1 + h;
    if (x <= a2) return x;
    x = 0.5f * (a1 + a2 + std::sqrt(2 * h * h - (a1 - a2) * (a1 - a2)));
    if (x <= a3) return x;
    const float s = a1 + a2 + a3, q = a1 * a1 + a2 * a2 + a3 * a3;
    return (s + std::sqrt(std::max(0.f, s * s - 3 * (q - h * h)))) / 3;
}

// A leaf's voxels padded by one voxel on each face with its face neighbours' (10³), so that a pass reads the six
// neighbours at fixed strides: the voxels' values where there is a leaf, `missing` where there is none.
struct PaddedLeaf {
    static constexpr int kX = 100, kY = 10, kZ = 1;
    static constexpr int at(int x, int y, int z) { return (x + 1) * kX + (y + 1) * kY + (z + 1) * kZ; }
    static constexpr int at(int offset) { return at(offset >> 6, (offset >> 3) & 7, offset & 7); }
    std::array<float, 1000> m;

    // The 12 edges and 8 corners of the padding are never read (a face-neighbour stencil never leaves a face), so
    // they are not written. row(n, values, q, dst) writes row q (voxels q·8 … q·8 + 7, along z) of leaf n with
    // buffer `values` (t.data[n]) to dst[0 … 7]; voxel(n, values, i) gives its voxel i. Rows along z stay
    // contiguous in the padded copy, so the leaf itself and the rows beside it across its ±x and ±y faces are
    // copied a row at a time, the voxels beyond its ±z faces one by one.
    template <class Row, class Voxel>
    void load(const LeafTable& t, std::size_t l, float missing, Row row, Voxel voxel) {
        loadOwn(t, l, row);
        for (int q = 0; q < 64; ++q) loadOutside(t, l, q, missing, row, voxel);
    }
    template <class Row>
    void loadOwn(const LeafTable& t, std::size_t l, Row row) {
        const float* values = t.data[l];
        for (int q = 0; q < 64; ++q) row(int(l), values, q, &m[std::size_t(at(q >> 3, q & 7, 0))]);
    }
    // What row q, (x, y) = (q / 8, q % 8), reads beyond the leaf: its end voxels' ±z neighbours, and the neighbouring
    // leaf's row beside it where q lies on an x or y face. Each padding voxel is read by one row only. Always
    // inlined: as a call per row from the sweeps it cost 4 % of the redistancing.
    template <class Row, class Voxel>
    __attribute__((always_inline)) void loadOutside(const LeafTable& t, std::size_t l, int q, float missing, Row row,
                                                    Voxel voxel) {
        const int x = q >> 3, y = q & 7;
        auto beyondZ = [&](int k, int i) {
            const int n = t.next[l][std::size_t(k)];
            return n < 0 ? missing : voxel(n, t.data[std::size_t(n)], i);
        };
        auto beside = [&](int k, int from, int to) {
            const int n = t.next[l][std::size_t(k)];
            float* dst = &m[std::size_t(to)];
            if (n < 0) std::fill(dst, dst + 8, missing);
            else row(n, t.data[std::size_t(n)], from, dst);
        };
        m[std::size_t(at(x, y, -1))] = beyondZ(4, q * 8 + 7);
        m[std::size_t(at(x, y, 8))] = beyondZ(5, q * 8);
        if (x == 0) beside(0, 7 * 8 + y, at(-1, y, 0));
        if (x == 7) beside(1, y, at(8, y, 0));
        if (y == 0) beside(2, x * 8 + 7, at(x, -1, 0));
        if (y == 7) beside(3, x * 8, at(x, 8, 0));
    }

    // The sweeps' loads, of |φ|: the leaf's own rows at once, and what a row reads beyond the leaf only for the
    // rows a sweep updates (sweepLeaf). A sweep updates ~40 % of the rows: loading all six faces for every leaf
    // swept took a quarter of the sweeps (the ±z faces alone touch every cache line of both neighbours).
    static constexpr auto magnitudeRow = [](int, const float* values, int q, float* dst) {
        for (int z = 0; z < 8; ++z) dst[z] = std::abs(values[q * 8 + z]);
    };
    static constexpr auto magnitude = [](int, const float* values, int i) { return std::abs(values[i]); };
    void ownMagnitudes(const LeafTable& t, std::size_t l) { loadOwn(t, l, magnitudeRow); }
    void outsideMagnitudes(const LeafTable& t, std::size_t l, int q, float missing) {
        loadOutside(t, l, q, missing, magnitudeRow, magnitude);
    }
};

// The interface voxels' first-order distances h / √(Σ_a 1/d_a²) (signed), per leaf, from the input φ; the
// inactive neighbours are unknown (NaN in the padded copy). Each leaf's list is sorted by voxel offset.
using InterfaceValues = std::vector<std::vector<std::pair<openvdb::Index, float>>>;

// Σ_a 1/d_a² at the 8 voxels of a row along z (`m` its first voxel in the padded copy), d_a = φ / (φ − φ_n) the
// fraction of the way to the nearer crossing along axis a (axes without one add nothing), in double as the scalar
// form computes it, so that both give the same values.
#if defined(__AVX512F__)
inline __m512d inverseCrossingSquares(const float* m) {
    const __m512d phi = widen(_mm256_loadu_ps(m)), zero = _mm512_setzero_pd();
    const __mmask8 negative = _mm512_cmp_pd_mask(phi, zero, _CMP_LT_OQ);
    const __m512d far = _mm512_set1_pd(std::numeric_limits<double>::max());  // no crossing yet
    __m512d sum = zero;
    for (int stride : {PaddedLeaf::kX, PaddedLeaf::kY, PaddedLeaf::kZ}) {
        __m512d d = far;
        __mmask8 any = 0;
        for (int n : {-stride, stride}) {
            const __m512d phin = widen(_mm256_loadu_ps(m + n));
            const __mmask8 crossing = _mm512_cmp_pd_mask(phin, phin, _CMP_ORD_Q) &
                                      (negative ^ _mm512_cmp_pd_mask(phin, zero, _CMP_LT_OQ));
            if (crossing == 0) continue;  // the divisions are most of the cost, and most rows cross nowhere
            const __m512d f = _mm512_abs_pd(_mm512_div_pd(phi, _mm512_sub_pd(phi, phin)));
            d = _mm512_mask_blend_pd(crossing & _mm512_cmp_pd_mask(f, d, _CMP_LT_OQ), d, f);
            any |= crossing;
        }
        if (any) sum = _mm512_mask_add_pd(sum, any, sum, _mm512_div_pd(_mm512_set1_pd(1.0), _mm512_mul_pd(d, d)));
    }
    return sum;
}
#endif

InterfaceValues interfaceValues(const LeafTable& t, float h) {
    InterfaceValues out(t.leaves.size());
    const float unknown = std::numeric_limits<float>::quiet_NaN();
    std::vector<openvdb::util::NodeMask<3>> active(t.leaves.size());
    for (std::size_t l = 0; l < active.size(); ++l) active[l] = t.leaves[l]->getValueMask();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, t.leaves.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
        PaddedLeaf block;
        std::array<std::pair<openvdb::Index, float>, kLeafVoxels> found;
        for (std::size_t l = r.begin(); l != r.end(); ++l) {
            block.load(
                t, l, unknown,
                [&](int n, const float* values, int q, float* dst) {
                    const int on = active[std::size_t(n)].getWord<std::uint8_t>(openvdb::Index(q));
                    for (int z = 0; z < 8; ++z) dst[z] = on >> z & 1 ? values[q * 8 + z] : unknown;
                },
                [&](int n, const float* values, int i) {
                    return active[std::size_t(n)].isOn(openvdb::Index(i)) ? values[i] : unknown;
                });
            std::size_t count = 0;  // into `found`, then one allocation per leaf
            auto add = [&](openvdb::Index i, float phi, double sum) {
                if (phi == 0 || sum > 0) found[count++] = {i, phi == 0 ? 0.f : std::copysign(float(h / std::sqrt(sum)), phi)};
            };
#if defined(__AVX512F__)
            for (int row = 0; row < 64; ++row) {
                const int on = active[l].getWord<std::uint8_t>(openvdb::Index(row));
                if (on == 0) continue;
                const float* m = &block.m[std::size_t(PaddedLeaf::at(row >> 3, row & 7, 0))];
                alignas(64) double sum[8];
                _mm512_store_pd(sum, inverseCrossingSquares(m));
                for (int z = 0; z < 8; ++z)
                    if (on >> z & 1) add(openvdb::Index(row * 8 + z), m[z], sum[z]);
            }
#else
            for (auto v = t.leaves[l]->cbeginValueOn(); v; ++v) {
                const int b = PaddedLeaf::at(int(v.pos()));
                const float phi = block.m[std::size_t(b)];
                double sum = 0;
                for (int stride : {PaddedLeaf::kX, PaddedLeaf::kY, PaddedLeaf::kZ}) {
                    double d = std::numeric_limits<double>::max();
                    for (int n : {b - stride, b + stride}) {
                        const float phin = block.m[std::size_t(n)];
                        if (std::isnan(phin) || (phi < 0) == (phin < 0)) continue;
                        d = std::min(d, std::abs(double(phi) / (double(phi) - double(phin))));
                    }
                    if (d < std::numeric_limits<double>::max()) sum += 1 / (d * d);
                }
                add(v.pos(), phi, sum);
            }
#endif
            out[l].assign(found.begin(), found.begin() + std::ptrdiff_t(count));
        }
    });
    return out;
}

#if defined(__AVX2__)
// godunov() on 8 lanes at once, the same float operations (a negative root gives NaN, which fails x ≤ a3 as in
// the scalar form); the values may differ from the scalar form's by its FMA contractions (a few float ulps).
inline __m256 godunov8(__m256 a, __m256 b, __m256 c, __m256 h) {
    const __m256 a1 = _mm256_min_ps(_mm256_min_ps(a, b), c), a3 = _mm256_max_ps(_mm256_max_ps(a, b), c);
    const __m256 a2 = _mm256_max_ps(_mm256_min_ps(a, b), _mm256_min_ps(_mm256_max_ps(a, b), c));
    const __m256 two = _mm256_set1_ps(2.f), three = _mm256_set1_ps(3.f);
    const __m256 x1 = _mm256_add_ps(a1, h);
    const __m256 d = _mm256_sub_ps(a1, a2);
    const __m256 root2 = _mm256_sqrt_ps(_mm256_sub_ps(_mm256_mul_ps(_mm256_mul_ps(two, h), h), _mm256_mul_ps(d, d)));
    const __m256 x2 = _mm256_mul_ps(_mm256_set1_ps(0.5f), _mm256_add_ps(_mm256_add_ps(a1, a2), root2));
    const __m256 s = _mm256_add_ps(_mm256_add_ps(a1, a2), a3);
    const __m256 q = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a1, a1), _mm256_mul_ps(a2, a2)), _mm256_mul_ps(a3, a3));
    const __m256 disc = _mm256_sub_ps(_mm256_mul_ps(s, s), _mm256_mul_ps(three, _mm256_sub_ps(q, _mm256_mul_ps(h, h))));
    const __m256 x3 = _mm256_div_ps(_mm256_add_ps(s, _mm256_sqrt_ps(_mm256_max_ps(disc, _mm256_setzero_ps()))), three);
    const __m256 x23 = _mm256_blendv_ps(x3, x2, _mm256_cmp_ps(x2, a3, _CMP_LE_OQ));
    return _mm256_blendv_ps(x23, x1, _mm256_cmp_ps(x1, a2, _CMP_LE_OQ));
}
#endif

// The rows of a leaf beside the rows `rows` along x and y, and those rows (bit x·8 + y: the row along z at (x, y)).
constexpr std::uint64_t kRowsAtY0 = 0x0101010101010101ull, kRowsAtY7 = 0x8080808080808080ull;
inline std::uint64_t besideRows(std::uint64_t rows) {
    return rows | rows << 8 | rows >> 8 | ((rows << 1) & ~kRowsAtY0) | ((rows >> 1) & ~kRowsAtY7);
}

// One sweep over the rows `dirty` (bit x·8 + y: the row of 8 voxels along z at (x, y)) of leaf l, its own rows in
// `block` (|φ|, unknown where not known yet; what a row reads beyond the leaf is loaded for the rows it updates):
// each free voxel takes Godunov's update of its neighbours where that is below both the band and its own value,
// keeping φ's sign; returns the rows in which a voxel changed. With AVX2 a row is updated at once from the values
// before the row's update (Jacobi along z, Gauss–Seidel across rows, rows in reverse every other sweep): the bound
// on the sweeps needed (redistanceNarrowBand) holds for Jacobi too, so the fixed point is the same, to rounding. A
// row left out must be one whose inputs have not changed since it was last updated (its update would change
// nothing); the rows beside a changed row join `dirty`.
std::uint64_t sweepLeaf(const LeafTable& t, std::size_t l, PaddedLeaf& block, const openvdb::util::NodeMask<3>& free,
                        std::uint64_t dirty, float h, float band, bool reverse) {
    using P = PaddedLeaf;
    float* phi = t.data[l];
    std::uint64_t changed = 0, padded = 0;  // rows whose outside voxels are loaded
    auto reach = [&](int row) {
        if (padded >> row & 1) return;
        block.outsideMagnitudes(t, l, row, kUnknown);
        padded |= std::uint64_t(1) << row;
    };
    // The rows to sweep so far first, in one loop (their neighbours' cache misses overlap); rows that join later as
    // they go.
    for (std::uint64_t rows = dirty; rows; rows &= rows - 1) {
        const int row = __builtin_ctzll(rows);
        if (free.getWord<std::uint8_t>(openvdb::Index(row))) reach(row);
    }
#if defined(__AVX2__)
    const __m256 vh = _mm256_set1_ps(h), vband = _mm256_set1_ps(band), sign = _mm256_set1_ps(-0.f);
    const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    for (int k = 0; k < 64; ++k) {
        const int row = reverse ? 63 - k : k;  // (x, y) = (row / 8, row % 8); its voxels' offsets are row·8 + z
        const int word = free.getWord<std::uint8_t>(openvdb::Index(row));
        if (word == 0 || !(dirty >> row & 1)) continue;
        reach(row);
        float* m = &block.m[std::size_t(P::at(row >> 3, row & 7, 0))];
        const __m256 own = _mm256_loadu_ps(m);
        const __m256 ax = _mm256_min_ps(_mm256_loadu_ps(m - P::kX), _mm256_loadu_ps(m + P::kX));
        const __m256 ay = _mm256_min_ps(_mm256_loadu_ps(m - P::kY), _mm256_loadu_ps(m + P::kY));
        const __m256 az = _mm256_min_ps(_mm256_loadu_ps(m - P::kZ), _mm256_loadu_ps(m + P::kZ));
        const __m256 isFree = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(word), bit), bit));
        const __m256 least = _mm256_min_ps(_mm256_min_ps(ax, ay), az);
        const __m256 near = _mm256_and_ps(isFree, _mm256_cmp_ps(_mm256_add_ps(least, vh), vband, _CMP_LT_OQ));
        if (_mm256_testz_ps(near, near)) continue;  // nothing known close enough
        const __m256 x = godunov8(ax, ay, az, vh);
        const __m256 take =
            _mm256_and_ps(near, _mm256_and_ps(_mm256_cmp_ps(x, vband, _CMP_LT_OQ), _mm256_cmp_ps(x, own, _CMP_LT_OQ)));
        if (_mm256_testz_ps(take, take)) continue;
        _mm256_storeu_ps(m, _mm256_blendv_ps(own, x, take));
        float* p = phi + row * 8;
        const __m256 old = _mm256_loadu_ps(p);
        _mm256_storeu_ps(p, _mm256_blendv_ps(old, _mm256_or_ps(x, _mm256_and_ps(old, sign)), take));
        changed |= std::uint64_t(1) << row;
        dirty |= besideRows(std::uint64_t(1) << row);  // the rows after it in this sweep read its new values
    }
#else
    for (int k = 0; k < kLeafVoxels; ++k) {
        const int i = reverse ? kLeafVoxels - 1 - k : k;
        if (!free.isOn(openvdb::Index(i)) || !(dirty >> (i >> 3) & 1)) continue;
        reach(i >> 3);
        const int b = P::at(i >> 6, (i >> 3) & 7, i & 7);
        const std::array<float, 3> a = {std::min(block.m[std::size_t(b - P::kX)], block.m[std::size_t(b + P::kX)]),
                                        std::min(block.m[std::size_t(b - P::kY)], block.m[std::size_t(b + P::kY)]),
                                        std::min(block.m[std::size_t(b - P::kZ)], block.m[std::size_t(b + P::kZ)])};
        if (std::min({a[0], a[1], a[2]}) + h >= band) continue;  // nothing known close enough
        const float x = godunov(a, h);
        if (x < band && x < block.m[std::size_t(b)])
            block.m[std::size_t(b)] = x, phi[i] = std::copysign(x, phi[i]), changed |= std::uint64_t(1) << (i >> 3),
            dirty |= besideRows(std::uint64_t(1) << (i >> 3));
    }
#endif
    return changed;
}

// The rows of leaf l whose inputs may have changed since they were last updated: those that changed, or that
// border a changed row (in this leaf or a face neighbour), in the last sweep or so far in this one (`before` and
// `now`, rows per leaf as in sweepLeaf). A row's inputs are its own voxels, the rows beside it along x and y, and
// the end voxels of the rows at the same (x, y) in the ±z neighbours.
std::uint64_t rowsToSweep(const LeafTable& t, const std::vector<std::uint64_t>& before, const std::vector<std::uint64_t>& now,
                          std::size_t l) {
    std::uint64_t d = besideRows(before[l]);
    auto next = [&](int k) {
        const int n = t.next[l][std::size_t(k)];
        return n < 0 ? std::uint64_t(0) : before[std::size_t(n)] | now[std::size_t(n)];
    };
    d |= next(0) >> 56;               // its rows at x = 7 beside ours at x = 0
    d |= next(1) << 56;               // its x = 0 beside our x = 7
    d |= (next(2) & kRowsAtY7) >> 7;  // its y = 7 beside our y = 0
    d |= (next(3) & kRowsAtY0) << 7;  // its y = 0 beside our y = 7
    d |= next(4) | next(5);           // the same rows along z
    return d;
}

// Gauss–Seidel sweeps of Godunov updates in place, leaf colour by leaf colour: the 8 colours of (x, y, z) leaf
// parity, so that no two leaves swept at once share a face and the result does not depend on the threads. Each
// leaf's voxels are visited in offset order (sweepLeaf), reversed every other sweep; a leaf none of whose face
// neighbours (nor itself) changed in the last sweep is skipped, and so is each row whose inputs did not change
// (rowsToSweep). A value keeps its sign; its magnitude only decreases; values ≥ band stay unknown (no value below
// the band depends on them). `changed` holds each leaf's rows changed in the last sweep (all, before the first);
// returns whether any voxel changed.
bool sweep(const LeafTable& t, const std::vector<openvdb::util::NodeMask<3>>& free,
           const std::vector<std::vector<int>>& byColour, float h, float band, bool reverse,
           std::vector<std::uint64_t>& changed) {
    const std::vector<std::uint64_t> before = changed;
    auto nearChange = [&](std::size_t l) {
        if (before[l]) return true;
        for (int n : t.next[l])
            if (n >= 0 && before[std::size_t(n)]) return true;
        return false;
    };
    for (const std::vector<int>& colour : byColour)
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, colour.size(), 8), [&](const tbb::blocked_range<std::size_t>& r) {
            PaddedLeaf block;
            for (std::size_t c = r.begin(); c != r.end(); ++c) {
                const std::size_t l = std::size_t(colour[c]);
                changed[l] = 0;
                if (!nearChange(l) || free[l].isOff()) continue;
                const std::uint64_t dirty = rowsToSweep(t, before, changed, l);
                if (dirty == 0) continue;
                block.ownMagnitudes(t, l);
                changed[l] = sweepLeaf(t, l, block, free[l], dirty, h, band, reverse);
            }
        });
    return std::any_of(changed.begin(), changed.end(), [](std::uint64_t rows) { return rows != 0; });
}

// The leaf's active values clamped to ±band, its inactive ones restored to the background. With AVX-512 16 voxels
// at a time, the same values: min(band, |φ|) is std::min(|φ|, band), NaN included.
void finish(const Leaf& leaf, float* values, float band, float background) {
    int i = 0;
#if defined(__AVX512F__)
    const __m512 limit = _mm512_set1_ps(band), outside = _mm512_set1_ps(background);
    for (; i < kLeafVoxels; i += 16) {
        const __m512 v = _mm512_loadu_ps(values + i);
        // The zero-masked min: the unmasked one draws GCC 12's warning from its own header (see widen).
        const __m512 least = _mm512_maskz_min_ps(__mmask16(0xffff), limit, _mm512_abs_ps(v));
        _mm512_storeu_ps(values + i, _mm512_mask_blend_ps(sixteenOf(leaf.getValueMask(), i), outside, withSignOf(least, v)));
    }
#endif
    for (; i < kLeafVoxels; ++i)
        values[i] = leaf.isValueOn(openvdb::Index(i)) ? std::copysign(std::min(std::abs(values[i]), band), values[i]) : background;
}

}  // namespace

void redistanceNarrowBand(openvdb::FloatGrid& grid, float band) {
    const float h = float(grid.voxelSize()[0]);
    const float background = grid.background();
    const LeafTable t = leafTable(grid.tree());
    const InterfaceValues onInterface = interfaceValues(t, h);
    // In place: the interface voxels take their distances (and are frozen), every other voxel of a leaf, active
    // or not, becomes ±unknown (inactive voxels are read as unknown and restored at the end).
    const std::vector<float*>& values = t.data;
    std::vector<openvdb::util::NodeMask<3>> frozen(t.leaves.size());
    std::vector<std::vector<int>> byColour(8);
    for (std::size_t l = 0; l < t.leaves.size(); ++l) {
        const openvdb::Coord o = t.leaves[l]->origin() >> 3;
        byColour[std::size_t((o.x() & 1) | (o.y() & 1) << 1 | (o.z() & 1) << 2)].push_back(int(l));
    }
    tbb::parallel_for(std::size_t(0), t.leaves.size(), [&](std::size_t l) {
        for (int i = 0; i < kLeafVoxels; ++i) values[l][i] = std::copysign(kUnknown, values[l][i]);
        for (const auto& [i, d] : onInterface[l]) values[l][i] = d, frozen[l].setOn(i);
    });
    // Each update adds at least h/√3 to the least neighbour it uses, so a value below the band is final after
    // ⌈√3 band / h⌉ + 1 sweeps (Gauss–Seidel needs at most as many as Jacobi: its values are never larger).
    const int maxSweeps = int(std::ceil(std::sqrt(3.0) * band / h)) + 1;
    std::vector<openvdb::util::NodeMask<3>> free(t.leaves.size());
    for (std::size_t l = 0; l < t.leaves.size(); ++l) free[l] = t.leaves[l]->getValueMask() & !frozen[l];
    std::vector<std::uint64_t> changed(t.leaves.size(), ~std::uint64_t(0));
    for (int s = 0; s < maxSweeps && sweep(t, free, byColour, h, band, s % 2 == 1, changed); ++s) {
    }
    tbb::parallel_for(std::size_t(0), t.leaves.size(), [&](std::size_t l) { finish(*t.leaves[l], values[l], band, background); });
}

}  // namespace swirl
