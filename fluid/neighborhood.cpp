#include "fluid/neighborhood.h"

#include "fluid/parallel.h"

#include <tbb/parallel_sort.h>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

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
        throw std::runtime_error("simulation domain too large for the neighborhood grid: more than 2e9 cells");
    return g;
}

void CellGrid::build(const GridSpec& spec, const Vec3* x, std::size_t n, bool markBlocks) {
    spec_ = spec;
    const std::size_t cells = spec.cellCount();
    cellStart_.assign(cells + 1, 0);
    cellOfParticle_.resize(n);
    sortedIds_.resize(n);
    sx_.resize(n);
    sy_.resize(n);
    sz_.resize(n);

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
    forEachParticle(n, [&](std::size_t k) {
        const Vec3& p = x[sortedIds_[k]];
        sx_[k] = p[0];
        sy_[k] = p[1];
        sz_[k] = p[2];
    });
    if (markBlocks)
        markOccupiedBlocks();
    else
        blockOccupied_.clear();
}

// A cell is marked if any cell within ±1 along each axis holds a particle: the occupancy dilated along x, then
// y, then z (each pass parallel over z-planes; the result does not depend on the threads).
void CellGrid::markOccupiedBlocks() {
    const int nx = spec_.dims[0], ny = spec_.dims[1], nz = spec_.dims[2];
    const std::size_t plane = std::size_t(nx) * ny;
    blockOccupied_.resize(spec_.cellCount());
    blockScratch_.resize(spec_.cellCount());
    std::uint8_t* a = blockOccupied_.data();
    std::uint8_t* t = blockScratch_.data();
    const Index* start = cellStart_.data();
    // a: occupied cells dilated along x.
    parallelChunks(std::size_t(nz), [&](std::size_t z) {
        for (std::size_t row = z * plane, end = row + plane; row < end; row += std::size_t(nx))
            for (int i = 0; i < nx; ++i) {
                const std::size_t lo = row + std::size_t(std::max(i - 1, 0)), hi = row + std::size_t(std::min(i + 1, nx - 1));
                a[row + std::size_t(i)] = start[hi + 1] > start[lo];  // cells lo..hi are one run of sorted slots
            }
    });
    // t: a dilated along y.
    parallelChunks(std::size_t(nz), [&](std::size_t z) {
        const std::uint8_t* az = a + z * plane;
        std::uint8_t* tz = t + z * plane;
        for (int y = 0; y < ny; ++y)
            for (int i = 0; i < nx; ++i) {
                std::uint8_t v = 0;
                for (int k = std::max(y - 1, 0); k <= std::min(y + 1, ny - 1); ++k) v |= az[std::size_t(k) * nx + i];
                tz[std::size_t(y) * nx + i] = v;
            }
    });
    // a: t dilated along z.
    parallelChunks(std::size_t(nz), [&](std::size_t z) {
        std::uint8_t* az = a + z * plane;
        for (std::size_t c = 0; c < plane; ++c) {
            std::uint8_t v = 0;
            for (int k = std::max(int(z) - 1, 0); k <= std::min(int(z) + 1, nz - 1); ++k) v |= t[std::size_t(k) * plane + c];
            az[c] = v;
        }
    });
}

std::size_t CellGrid::memoryBytes() const {
    return (cellStart_.capacity() + sortedIds_.capacity() + cellOfParticle_.capacity()) * sizeof(Index) +
           (sx_.capacity() + sy_.capacity() + sz_.capacity()) * sizeof(Real) + blockOccupied_.capacity() +
           blockScratch_.capacity();
}

namespace {

// The kernel's shape W_ij/σ of one chunk's pairs: per thread, grown to the largest chunk once.
std::vector<Real>& kernelShapeScratch() {
    thread_local std::vector<Real> y;
    return y;
}

// v's data with room for at least n values (grown rarely: the buffers are kept between steps).
Real* grownTo(std::vector<Real>& v, std::size_t n) {
    if (v.size() < n) {
        v.reserve(n);
        v.resize(n);
    }
    return v.data();
}

// Room a scan needs past its candidates: the SIMD scan stores 16 lanes where it keeps fewer.
constexpr std::size_t kScanSlack = 16;

// Appends the candidates k in [begin, end) of the sorted grid closer than √r2 to xi (and not `self`) to o (ids)
// and od (squared distances) from position cnt on, in candidate order; returns the new count. The buffers
// must have room for all the candidates and kScanSlack more. With AVX-512 sixteen candidates at a time, the kept
// ones packed in a register and stored whole (the lanes past them are overwritten later; a compress straight to
// memory is slow on AMD's Zen 4 and 5: 4 % of the bench's search). The arithmetic is what GCC makes of the
// scalar loop under its default -ffp-contract=fast, fma(dz, dz, fma(dx, dx, dy²)), so both paths keep the same
// pairs with the same bits (checked: the same particles, byte for byte, as the scalar build on the dragons scene).
inline std::size_t scanRun(Index begin, Index end, const Vec3& xi, Real r2, Index self, const Real* sx, const Real* sy,
                           const Real* sz, const Index* ids, Index* o, Real* od, std::size_t cnt) {
    Index k = begin;
#if defined(__AVX512F__) && !defined(SWIRL_DOUBLE)
    const __m512 px = _mm512_set1_ps(xi[0]), py = _mm512_set1_ps(xi[1]), pz = _mm512_set1_ps(xi[2]);
    const __m512 radius2 = _mm512_set1_ps(r2);
    const __m512i selfId = _mm512_set1_epi32(int(self));
    for (; k < end; k += 16) {
        const __mmask16 lanes = end - k >= 16 ? __mmask16(0xffff) : __mmask16((1u << (end - k)) - 1);
        const __m512 dx = _mm512_sub_ps(_mm512_maskz_loadu_ps(lanes, sx + k), px);
        const __m512 dy = _mm512_sub_ps(_mm512_maskz_loadu_ps(lanes, sy + k), py);
        const __m512 dz = _mm512_sub_ps(_mm512_maskz_loadu_ps(lanes, sz + k), pz);
        const __m512 d2 = _mm512_fmadd_ps(dz, dz, _mm512_fmadd_ps(dx, dx, _mm512_mul_ps(dy, dy)));
        const __m512i id = _mm512_maskz_loadu_epi32(lanes, ids + k);
        const __mmask16 keep = _mm512_mask_cmp_ps_mask(lanes, d2, radius2, _CMP_LT_OQ) &
                               _mm512_cmpneq_epi32_mask(id, selfId);
        _mm512_storeu_si512(o + cnt, _mm512_maskz_compress_epi32(keep, id));
        _mm512_storeu_ps(od + cnt, _mm512_maskz_compress_ps(keep, d2));
        cnt += std::size_t(__builtin_popcount(keep));
    }
#endif
    for (; k < end; ++k) {
        const Real dx = sx[k] - xi[0], dy = sy[k] - xi[1], dz = sz[k] - xi[2];
        const Real d2 = dx * dx + dy * dy + dz * dz;
        o[cnt] = ids[k];
        od[cnt] = d2;
        // Branch-free append: the slot is overwritten unless kept.
        cnt += std::size_t((d2 < r2) & (ids[k] != self));
    }
    return cnt;
}

}  // namespace

namespace {

// What a scan of the query particles reads: the points, the grid of candidates and the search's reach.
struct ScanQuery {
    const Vec3* xq;
    const CellGrid& grid;
    Real radius, r2;
    int reach;
    bool blocks;       // the grid's marked blocks let a particle in an empty one skip its scan
    bool excludeSelf;  // the query points are the grid's own particles
};

// Grows a chunk's buffers (rarely: they are kept between steps) so that n pairs and `candidates` more fit. The size
// is the chunk's pairs so far (n after `done` of its `size` particles) extrapolated to the whole chunk, plus 6 %,
// plus room for one particle's candidates (the scan writes every candidate before deciding to keep it): doubling
// left the buffers 1.5× larger than their pairs on average (170 MB of 683 at 1M particles). (reserve first: resize
// alone would double the capacity.)
void growChunkBuffers(std::vector<Index>& buf, std::vector<Real>& d2buf, std::size_t n, std::size_t done,
                      std::size_t chunkParticles, std::size_t candidates) {
    const std::size_t projected = done ? n * chunkParticles / done : 0;
    const std::size_t size = std::max(projected + projected / 16, n) + 2 * candidates + 256;
    buf.reserve(size);
    buf.resize(size);
    d2buf.reserve(size);
    d2buf.resize(size);
}

// The candidates of query particles [b, e) closer than the radius, appended to the chunk's buffers (ids, squared
// distances), with each particle's start and count; returns the pairs written.
std::size_t scanChunk(const ScanQuery& q, std::size_t b, std::size_t e, std::vector<Index>& buf, std::vector<Real>& d2buf,
                      Index* start, Index* count) {
    const Index* ids = q.grid.sortedIds();
    const Real *sx = q.grid.sortedX(), *sy = q.grid.sortedY(), *sz = q.grid.sortedZ();
    std::size_t n = 0;
    for (std::size_t i = b; i < e; ++i) {
        const Vec3 xi = q.xq[i];
        if (q.blocks && q.grid.blockEmpty(xi)) {
            start[i] = Index(n);
            count[i] = 0;
            continue;
        }
        Index rb[CellGrid::kMaxRuns], re[CellGrid::kMaxRuns];
        const int runs = q.grid.candidateRuns(xi, q.radius, q.reach, rb, re);
        std::size_t candidates = 0;
        for (int k = 0; k < runs; ++k) candidates += re[k] - rb[k];
        if (buf.size() < n + candidates + kScanSlack) growChunkBuffers(buf, d2buf, n, i - b, e - b, candidates);
        Index* o = buf.data() + n;
        Real* od = d2buf.data() + n;
        const Index self = q.excludeSelf ? Index(i) : Index(~0u);
        std::size_t cnt = 0;
        for (int run = 0; run < runs; ++run) cnt = scanRun(rb[run], re[run], xi, q.r2, self, sx, sy, sz, ids, o, od, cnt);
        start[i] = Index(n);
        count[i] = Index(cnt);
        n += cnt;
    }
    return n;
}

// The kernel terms of a chunk's n pairs, from their squared distances g: f_ij in place of g, W_ij into wp where
// the list keeps it, and kernelSum[i] = Σ_j w_j W_ij for the chunk's particles [b, e) where asked. One loop over
// the pairs (one square root each) gives f_ij and the kernel's shape W_ij/σ; the sums then read the shapes as
// s += σ · shape: the expression each sum had when it computed W itself, so the compiler rounds it the same way
// (an in-order vector reduction for whole groups of sixteen pairs, scalar FMAs for the rest: the rounding depends
// on this form, and the probe tests' resting column notices a change).
void kernelTerms(const CubicSplineKernel& kern, std::size_t n, Real* g, Real* wp, const Index* o, const Index* start,
                 const Index* count, std::size_t b, std::size_t e, const Real* weights, Real* kernelSum) {
    if (!kernelSum && !wp) {
        for (std::size_t k = 0; k < n; ++k) g[k] = kern.gradFactor(g[k]);
        return;
    }
    Real* y = grownTo(kernelShapeScratch(), n);
    const Real sigma = kern.sigma();
    auto pairTerms = [&](std::size_t k) {
        const Real r2 = g[k];
        y[k] = kern.shapeFromSquared(r2);
        g[k] = kern.gradFactor(r2);
    };
    if (wp)
        for (std::size_t k = 0; k < n; ++k) pairTerms(k), wp[k] = sigma * y[k];
    else
        for (std::size_t k = 0; k < n; ++k) pairTerms(k);
    if (!kernelSum) return;
    for (std::size_t i = b; i < e; ++i) {
        Real s = 0;
        const std::size_t k0 = start[i], k1 = k0 + count[i];
        if (weights)
            for (std::size_t k = k0; k < k1; ++k) s += weights[o[k]] * (sigma * y[k]);
        else
            for (std::size_t k = k0; k < k1; ++k) s += sigma * y[k];
        kernelSum[i] = s;
    }
}

}  // namespace

void findNeighbors(const Vec3* xq, std::size_t nq, const CellGrid& grid, Real radius, bool excludeSelf,
                   const CubicSplineKernel* kernel, NeighborList& out, const Real* weights, Real* kernelSum,
                   bool storeKernelValues) {
    storeKernelValues = storeKernelValues && kernel;
    static_assert(NeighborList::kChunkSize == kChunk, "neighbor lists are chunked like the particle loops");
    const std::size_t chunks = chunkCount(nq);
    if (out.ids_.size() < chunks) out.ids_.resize(chunks);
    if (out.grad_.size() < chunks) out.grad_.resize(chunks);
    if (storeKernelValues && out.w_.size() < chunks) out.w_.resize(chunks);
    out.start_.resize(nq);
    out.count_.resize(nq);
    const int reach = int(std::ceil(double(radius) / grid.spec().cellSize - 1e-9));
    if (reach > 2) throw std::logic_error("findNeighbors: the grid's cells must be at least radius/2 wide");
    // blocks: the marked blocks are one cell wide.
    const ScanQuery q{xq, grid, radius, radius * radius, reach, reach == 1, excludeSelf};
    // Pairs used in each chunk buffer; kept in the list so that a step does not allocate.
    std::vector<std::size_t>& used = out.used_;
    used.assign(chunks, 0);

    parallelChunks(chunks, [&](std::size_t c) {
        std::vector<Index>& buf = out.ids_[c];
        std::vector<Real>& d2buf = out.grad_[c];
        const std::size_t b = c * kChunk, e = std::min(nq, b + kChunk);
        const std::size_t n = scanChunk(q, b, e, buf, d2buf, out.start_.data(), out.count_.data());
        if (kernel) {
            const CubicSplineKernel kern = *kernel;  // a local copy: no aliasing with the pair buffers
            Real* wp = storeKernelValues ? grownTo(out.w_[c], d2buf.size()) : nullptr;
            kernelTerms(kern, n, d2buf.data(), wp, buf.data(), out.start_.data(), out.count_.data(), b, e, weights,
                        kernelSum);
        }
        used[c] = n;
    });
    std::size_t total = 0;
    for (std::size_t c = 0; c < chunks; ++c) total += used[c];
    out.totalPairs_ = total;
}

std::size_t NeighborList::memoryBytes() const {
    std::size_t bytes = (start_.capacity() + count_.capacity()) * sizeof(Index);
    for (auto& b : ids_) bytes += b.capacity() * sizeof(Index);
    for (auto& b : grad_) bytes += b.capacity() * sizeof(Real);
    for (auto& b : w_) bytes += b.capacity() * sizeof(Real);
    return bytes;
}

std::uint64_t spreadBits3(std::uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
}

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
#ifdef SWIRL_THREADS_BACKEND
    std::sort(keys.begin(), keys.end());  // the TSan build keeps TBB's workers out (fluid/parallel.h)
#else
    tbb::parallel_sort(keys.begin(), keys.end());
#endif
    order.resize(n);
    forEachParticle(n, [&](std::size_t k) { order[k] = Index(keys[k] & 0xffffffffULL); });
}

}  // namespace swirl
