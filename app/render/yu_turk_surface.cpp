#include "app/render/yu_turk_surface.h"

#include "app/render/field_surface.h"
#include "app/render/vdb_leaf_table.h"

#include <Eigen/Eigenvalues>

#include <tbb/parallel_for.h>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

namespace swirl {

namespace {

using namespace field_surface;

constexpr int kMinNeighbours = 6;  // N_ε: fewer neighbours within R and the covariance says little
constexpr double kLoneScale = 0.5;  // k_n
// The surface's colour c: the lowest of 0.25 / 0.3 / 0.35 / 0.5 at which every piece's raw surface needs less than
// the offset's r/2 (the resting block's raw volume is 0.91 of its particles' at ½, 1.03 at 0.25) and the roughest
// measured case, the settled pool, is smoothest (docs/outputs.md).
constexpr double kIsoLevel = 0.3;
constexpr int kCovarianceReach = 2;  // the covariance's neighbourhood, in R

// One particle's kernel W(x) = weight · k((x − x̃)ᵀ G (x − x̃)) with support the ellipsoid (x − x̃)ᵀ G (x − x̃) < 1,
// whose bounding box has half extents `extent` (m).
struct Ellipsoid {
    double g[6];  // G's xx, xy, xz, yy, yz, zz (m⁻²)
    V3 extent;
    double weight;
};

Ellipsoid isotropic(double radius, double weight) {
    const double g = 1 / (radius * radius);
    return Ellipsoid{{g, 0, 0, g, 0, g}, V3(radius), weight};
}

// G = Q (A R)⁻² Qᵀ from the neighbours' covariance C (m²): axes √(σ_k / σ_max), at least 1 / k_r.
Ellipsoid fromCovariance(const Eigen::Matrix3d& C, double R, double ratio) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(C);
    const Eigen::Vector3d sigma = es.eigenvalues();  // ascending
    if (!(sigma[2] > 0)) return isotropic(R, 1);
    Eigen::Vector3d a;
    for (int k = 0; k < 3; ++k) a[k] = std::max(std::sqrt(std::max(sigma[k], 0.0) / sigma[2]), 1 / ratio);
    const Eigen::Matrix3d& Q = es.eigenvectors();
    const Eigen::Matrix3d G = Q * (a * R).cwiseAbs2().cwiseInverse().asDiagonal() * Q.transpose();
    const Eigen::Matrix3d Ginv = Q * (a * R).cwiseAbs2().asDiagonal() * Q.transpose();
    return Ellipsoid{{G(0, 0), G(0, 1), G(0, 2), G(1, 1), G(1, 2), G(2, 2)},
                     V3(std::sqrt(Ginv(0, 0)), std::sqrt(Ginv(1, 1)), std::sqrt(Ginv(2, 2))), 1 / a.prod()};
}

// Every particle's kernel: the seeds' smoothed centres and ellipsoids, the rest the isotropic kernel of radius R.
struct Kernels {
    static constexpr std::uint32_t kInterior = 0xffffffffu;
    std::vector<Vec3> centre;          // x̃_i, m
    std::vector<std::uint32_t> slot;   // into ellipsoid, or kInterior
    std::vector<Ellipsoid> ellipsoid;
    Ellipsoid interior;
    const Ellipsoid& of(std::uint32_t i) const { return slot[i] == kInterior ? interior : ellipsoid[slot[i]]; }
};

// Over the candidates within 2R of x: Σ w_C, Σ w_C d, Σ w_C d dᵀ (w_C = k(|d|² / (2R)²), d = x_j − x), and over
// those within R: their count, Σ w and Σ w d (w = k(|d|² / R²)). Eight candidates at a time with AVX-512.
struct NeighbourMoments {
    double sum = 0, sumC = 0;
    int neighbours = 0;
    Eigen::Vector3d m = Eigen::Vector3d::Zero(), mC = Eigen::Vector3d::Zero();
    Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
};
NeighbourMoments neighbourMoments(const CellIndex::Candidates& c, const V3& x, double invR2, double invRc2) {
    NeighbourMoments r;
    std::size_t j = 0;
#if defined(__AVX512F__)
    const __m512d px = _mm512_set1_pd(x[0]), py = _mm512_set1_pd(x[1]), pz = _mm512_set1_pd(x[2]);
    const __m512d one = _mm512_set1_pd(1.0), inv = _mm512_set1_pd(invR2), invC = _mm512_set1_pd(invRc2);
    __m512d s = _mm512_setzero_pd(), sx = s, sy = s, sz = s, sC = s, cx = s, cy = s, cz = s;
    __m512d xx = s, xy = s, xz = s, yy = s, yz = s, zz = s;
    int count = 0;
    for (; j < c.size(); j += 8) {
        const __mmask8 in = j + 8 <= c.size() ? __mmask8(0xff) : __mmask8((1u << (c.size() - j)) - 1);
        const __m512d dx = _mm512_sub_pd(_mm512_maskz_loadu_pd(in, &c.x[j]), px);
        const __m512d dy = _mm512_sub_pd(_mm512_maskz_loadu_pd(in, &c.y[j]), py);
        const __m512d dz = _mm512_sub_pd(_mm512_maskz_loadu_pd(in, &c.z[j]), pz);
        const __m512d d2 = _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx)));
        const __m512d qC = _mm512_mul_pd(d2, invC), q = _mm512_mul_pd(d2, inv);
        const __mmask8 nearC = _mm512_mask_cmp_pd_mask(in, qC, one, _CMP_LT_OQ);
        const __mmask8 near = _mm512_mask_cmp_pd_mask(in, q, one, _CMP_LT_OQ);
        const __m512d tC = _mm512_sub_pd(one, qC), t = _mm512_sub_pd(one, q);
        const __m512d wC = _mm512_maskz_mul_pd(nearC, _mm512_mul_pd(tC, tC), tC);
        const __m512d w = _mm512_maskz_mul_pd(near, _mm512_mul_pd(t, t), t);
        count += __builtin_popcount(near);
        s = _mm512_add_pd(s, w);
        sx = _mm512_fmadd_pd(w, dx, sx), sy = _mm512_fmadd_pd(w, dy, sy), sz = _mm512_fmadd_pd(w, dz, sz);
        sC = _mm512_add_pd(sC, wC);
        const __m512d wx = _mm512_mul_pd(wC, dx), wy = _mm512_mul_pd(wC, dy), wz = _mm512_mul_pd(wC, dz);
        cx = _mm512_add_pd(cx, wx), cy = _mm512_add_pd(cy, wy), cz = _mm512_add_pd(cz, wz);
        xx = _mm512_fmadd_pd(wx, dx, xx), xy = _mm512_fmadd_pd(wx, dy, xy), xz = _mm512_fmadd_pd(wx, dz, xz);
        yy = _mm512_fmadd_pd(wy, dy, yy), yz = _mm512_fmadd_pd(wy, dz, yz), zz = _mm512_fmadd_pd(wz, dz, zz);
    }
    r.neighbours = count;
    r.sum = vdb_leaves::sumLanes(s), r.sumC = vdb_leaves::sumLanes(sC);
    r.m = Eigen::Vector3d(vdb_leaves::sumLanes(sx), vdb_leaves::sumLanes(sy), vdb_leaves::sumLanes(sz));
    r.mC = Eigen::Vector3d(vdb_leaves::sumLanes(cx), vdb_leaves::sumLanes(cy), vdb_leaves::sumLanes(cz));
    const double e[6] = {vdb_leaves::sumLanes(xx), vdb_leaves::sumLanes(xy), vdb_leaves::sumLanes(xz),
                         vdb_leaves::sumLanes(yy), vdb_leaves::sumLanes(yz), vdb_leaves::sumLanes(zz)};
    r.second << e[0], e[1], e[2], e[1], e[3], e[4], e[2], e[4], e[5];
#endif
    for (; j < c.size(); ++j) {
        const Eigen::Vector3d d(c.x[j] - x[0], c.y[j] - x[1], c.z[j] - x[2]);
        const double d2 = d.squaredNorm(), wC = kernel(d2 * invRc2);
        if (wC == 0) continue;
        r.sumC += wC, r.mC += wC * d, r.second += wC * d * d.transpose();
        const double w = kernel(d2 * invR2);
        if (w > 0) ++r.neighbours, r.sum += w, r.m += w * d;
    }
    return r;
}

// Each seed's neighbours' weighted mean offset within R (the centre's smoothing) and their weighted covariance
// within 2R (Yu & Turk's neighbourhood r_i = 2h of a kernel of radius h; over R alone, ~20 neighbours, the axes are
// noisy from particle to particle: docs/outputs.md), both with Zhu & Bridson's weights; then the ellipsoids.
// Cells without seeds are skipped.
Kernels buildKernels(const ParticleView& p, const CellIndex& cells, const std::vector<char>& seeds,
                     const YuTurkSettings& s) {
    const double R = s.smoothingRadius, invR2 = 1 / (R * R), invRc2 = invR2 / (kCovarianceReach * kCovarianceReach);
    Kernels k;
    k.centre.assign(p.position, p.position + p.size);
    k.slot.assign(p.size, Kernels::kInterior);
    std::uint32_t n = 0;
    for (std::size_t i = 0; i < p.size; ++i)
        if (seeds[i]) k.slot[i] = n++;
    k.ellipsoid.resize(n);
    k.interior = isotropic(R, 1);
    const auto& order = cells.order();
    cells.forEachCellWithCandidates(
        [&](std::size_t first, std::size_t last, const CellIndex::Candidates& c) {
            for (std::size_t q = first; q < last; ++q) {
                const std::uint32_t i = order[q];
                if (!seeds[i]) continue;
                const V3 x = cells.position(i);
                const NeighbourMoments nm = neighbourMoments(c, x, invR2, invRc2);
                const Eigen::Vector3d m = nm.m / nm.sum, mC = nm.mC / nm.sumC;
                const Eigen::Matrix3d C = nm.second / nm.sumC - mC * mC.transpose();
                k.ellipsoid[k.slot[i]] = nm.neighbours - 1 < kMinNeighbours  // not counting itself
                                             ? isotropic(kLoneScale * R, 1 / std::pow(kLoneScale, 3))
                                             : fromCovariance(C, R, s.anisotropyRatio);
                for (int a = 0; a < 3; ++a) k.centre[i][a] = Real(x[a] + s.centreSmoothing * m[a]);
            }
        },
        [&](std::size_t first, std::size_t last) {
            for (std::size_t q = first; q < last; ++q)
                if (seeds[order[q]]) return true;
            return false;
        },
        kCovarianceReach);
    return k;
}

// Σ_j W_j at the 8³ voxels of the leaf at `origin`: every kernel whose box meets the leaf is scattered into the
// voxels of its ellipsoid, row by row along z (eight voxels at once with AVX-512). Summation order is the
// cell index's, so the result is reproducible. `centres` indexes the smoothed centres with cells of side R, the
// longest axis of any kernel.
void scatterIntoLeaf(const CellIndex& centres, const Kernels& k, const Coord& origin, double dx, double* colour) {
    constexpr int N = openvdb::FloatTree::LeafNodeType::DIM;
    const V3 o = V3(origin.x(), origin.y(), origin.z()) * dx;
    centres.forEachInBox(o, o + V3((N - 1) * dx), [&](std::uint32_t j) {
        const Ellipsoid& e = k.of(j);
        const V3 d = centres.position(j) - o;  // the centre in leaf-local metres
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::max(0, int(std::ceil((d[a] - e.extent[a]) / dx)));
            hi[a] = std::min(N - 1, int(std::floor((d[a] + e.extent[a]) / dx)));
            if (lo[a] > hi[a]) return;
        }
        const double* g = e.g;
        const double quarterInvGzz = 0.25 / g[5];  // a row's least q is A − B² / (4 g_zz)
        for (int a = lo[0]; a <= hi[0]; ++a) {
            const double u = a * dx - d[0];
            for (int b = lo[1]; b <= hi[1]; ++b) {
                const double v = b * dx - d[1];
                // q(w) = A + B w + g_zz w² along the row, w = c dx − d_z.
                const double A = g[0] * u * u + 2 * g[1] * u * v + g[3] * v * v, B = 2 * (g[2] * u + g[4] * v);
                if (A - B * B * quarterInvGzz >= 1) continue;  // the row's least q, at w = −B / (2 g_zz)
                double* row = colour + (a * N + b) * N;  // OpenVDB's leaf offset order: a row of N voxels along z
#if defined(__AVX512F__)
                static_assert(N == 8, "one AVX-512 register of doubles per row");
                // The row's N voxels at once (within the box's z range); each voxel's sum takes the kernels in the
                // same order.
                const __mmask8 in = __mmask8(((1u << (hi[2] + 1)) - 1) & ~((1u << lo[2]) - 1));
                const __m512d w = _mm512_fmsub_pd(_mm512_set_pd(7, 6, 5, 4, 3, 2, 1, 0), _mm512_set1_pd(dx), _mm512_set1_pd(d[2]));
                const __m512d q = _mm512_fmadd_pd(w, _mm512_fmadd_pd(_mm512_set1_pd(g[5]), w, _mm512_set1_pd(B)), _mm512_set1_pd(A));
                const __m512d one = _mm512_set1_pd(1.0);
                const __mmask8 near = _mm512_mask_cmp_pd_mask(in, q, one, _CMP_LT_OQ);
                const __m512d t = _mm512_sub_pd(one, q);
                const __m512d k = _mm512_maskz_mul_pd(near, _mm512_mul_pd(_mm512_mul_pd(t, t), t), _mm512_set1_pd(e.weight));
                _mm512_storeu_pd(row, _mm512_add_pd(_mm512_loadu_pd(row), k));
#else
                for (int c = lo[2]; c <= hi[2]; ++c) {
                    const double w = c * dx - d[2], t = 1 - (A + w * (B + g[5] * w));
                    if (t > 0) row[c] += e.weight * t * t * t;
                }
#endif
            }
        }
    });
}

// φ = (c_surface − c) R at every mask voxel, clamped to ±band (m): negative inside, its zero crossing the surface (the
// pipeline makes it a distance). Leaves run in parallel, one scatter per leaf.
openvdb::FloatGrid::Ptr rasterisePhi(const CellIndex& centres, const Kernels& k, const openvdb::MaskGrid& mask,
                                     double R, double latticeSum, float band) {
    auto grid = gridOnMask(mask, band);
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
    const double dx = grid->voxelSize()[0];
    constexpr int N3 = int(openvdb::FloatTree::LeafNodeType::SIZE);
    tbb::parallel_for(leaves.leafRange(), [&](const LeafRange& range) {
        std::array<double, N3> colour;
        for (auto leaf = range.begin(); leaf; ++leaf) {
            colour.fill(0);
            scatterIntoLeaf(centres, k, leaf->origin(), dx, colour.data());
            for (auto v = leaf->beginValueOn(); v; ++v) {
                const double phi = (kIsoLevel - colour[v.pos()] / latticeSum) * R;
                v.setValue(float(std::clamp(phi, -double(band), double(band))));
            }
        }
    });
    return grid;
}

}  // namespace

openvdb::FloatGrid::Ptr buildYuTurkSurface(const ParticleView& p, double dx, double halfWidth, const YuTurkSettings& s,
                                           const std::vector<Aabb>& tanks, StageTimer* stages) {
    const double R = s.smoothingRadius, latticeSum = fullLatticeSum(R / p.radius);
    // A face's surface lies about r beyond its outer centres, a lone particle's 1.3 r, within its support k_n R.
    const double reach = std::max(p.radius, kLoneScale * R);
    return field_surface::buildFieldSurface(
        p, dx, halfWidth, R, reach, tanks,
        [&](const CellIndex& cells, const openvdb::MaskGrid& mask, const std::vector<char>& seeds, float wideBand) {
            const Kernels k = buildKernels(p, cells, seeds, s);
            ParticleView smoothed = p;
            smoothed.position = k.centre.data();
            const CellIndex centres(smoothed, R);
            return rasterisePhi(centres, k, mask, R, latticeSum, wideBand);
        },
        stages);
}

}  // namespace swirl
