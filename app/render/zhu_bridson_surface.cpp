#include "app/render/zhu_bridson_surface.h"

#include "app/render/field_surface.h"

#include <tbb/parallel_for.h>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <memory>
#include <cmath>

namespace swirl {

namespace {

using namespace field_surface;

// Σ_j k_j and Σ_j k_j (x_j − o) at the 8³ voxels of one leaf of origin o (world, m).
struct LeafSums {
    static constexpr int N = openvdb::FloatTree::LeafNodeType::DIM;
    std::array<double, N * N * N> k{};
    std::array<std::array<double, N * N * N>, 3> moment{};  // per axis, so that a row of N voxels is contiguous
    V3 momentAt(int v) const { return V3(moment[0][std::size_t(v)], moment[1][std::size_t(v)], moment[2][std::size_t(v)]); }
};

// Scatters every particle that can reach the leaf into the voxels within R of it: each (particle, voxel) pair
// within R is visited once, where gathering per voxel tests the (3R)³ cells around it (about 6× as many pairs
// for R = 4r, voxel r). Summation order is the cell index's, so the result is reproducible.
void scatterIntoLeaf(const CellIndex& cells, const Coord& origin, double dx, double R, LeafSums& s) {
    constexpr int N = LeafSums::N;
    const V3 o = V3(origin.x(), origin.y(), origin.z()) * dx;
    const double Rv = R / dx, Rv2 = Rv * Rv;  // in voxels
    auto scatter = [&](const V3& d) {  // d = x_j − o
        const V3 pv = d / dx;            // leaf-local index coordinates
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::max(0, int(std::ceil(pv[a] - Rv)));
            hi[a] = std::min(N - 1, int(std::floor(pv[a] + Rv)));
            if (lo[a] > hi[a]) return;
        }
        for (int a = lo[0]; a <= hi[0]; ++a) {
            const double sa = (a - pv[0]) * (a - pv[0]);
            for (int b = lo[1]; b <= hi[1]; ++b) {
                const double sab = sa + (b - pv[1]) * (b - pv[1]);
                if (sab >= Rv2) continue;
                const int row = (a * N + b) * N;  // OpenVDB's leaf offset order: a row of N voxels along z
#if defined(__AVX512F__)
                static_assert(N == 8, "one AVX-512 register of doubles per row");
                // The row's N voxels at once; each voxel's sums still take the particles in the same order.
                const __mmask8 in = __mmask8(((1u << (hi[2] + 1)) - 1) & ~((1u << lo[2]) - 1));
                const __m512d dc = _mm512_sub_pd(_mm512_set_pd(7, 6, 5, 4, 3, 2, 1, 0), _mm512_set1_pd(pv[2]));
                const __m512d s2 = _mm512_div_pd(_mm512_fmadd_pd(dc, dc, _mm512_set1_pd(sab)), _mm512_set1_pd(Rv2));
                const __mmask8 near = _mm512_mask_cmp_pd_mask(in, s2, _mm512_set1_pd(1.0), _CMP_LT_OQ);
                const __m512d t = _mm512_sub_pd(_mm512_set1_pd(1.0), s2);
                const __m512d w = _mm512_maskz_mul_pd(near, _mm512_mul_pd(t, t), t);
                double* k = &s.k[std::size_t(row)];
                _mm512_storeu_pd(k, _mm512_add_pd(_mm512_loadu_pd(k), w));
                for (int axis = 0; axis < 3; ++axis) {
                    double* m = &s.moment[std::size_t(axis)][std::size_t(row)];
                    _mm512_storeu_pd(m, _mm512_fmadd_pd(w, _mm512_set1_pd(d[axis]), _mm512_loadu_pd(m)));
                }
#else
                for (int c = lo[2]; c <= hi[2]; ++c) {
                    const double w = kernel((sab + (c - pv[2]) * (c - pv[2])) / Rv2);
                    if (w == 0) continue;
                    s.k[std::size_t(row + c)] += w;
                    for (int axis = 0; axis < 3; ++axis) s.moment[std::size_t(axis)][std::size_t(row + c)] += w * d[axis];
                }
#endif
            }
        }
    };
    cells.forEachRunInBox(o, o + V3((N - 1) * dx), [&](std::size_t first, std::size_t last) {
        for (std::size_t k = first; k < last; ++k) scatter(cells.slotPosition(k) - o);
    });
}

// φ(x) = |x − x̄(x)| − r̄ (the header's formula) at every mask voxel, clamped to ±band; +band where no particle
// is within R (the distance there exceeds R − r̄ > 0). Leaves run in parallel (TBB), one scatter per leaf.
openvdb::FloatGrid::Ptr rasterisePhi(const CellIndex& cells, const openvdb::MaskGrid& mask, double R, double rbar,
                                     float band) {
    auto grid = gridOnMask(mask, band);
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
    const double dx = grid->voxelSize()[0];
    tbb::parallel_for(leaves.leafRange(), [&](const LeafRange& range) {
        auto sums = std::make_unique<LeafSums>();
        for (auto leaf = range.begin(); leaf; ++leaf) {
            *sums = LeafSums{};
            const Coord o = leaf->origin();
            scatterIntoLeaf(cells, o, dx, R, *sums);
            for (auto v = leaf->beginValueOn(); v; ++v) {
                const openvdb::Index i = v.pos();
                const Coord c = v.getCoord() - o;
                const V3 local = V3(c.x(), c.y(), c.z()) * dx;  // x − o
                const double phi = sums->k[i] > 0 ? (sums->momentAt(int(i)) / sums->k[i] - local).length() - rbar : band;
                v.setValue(float(std::clamp(phi, -double(band), double(band))));
            }
        }
    });
    return grid;
}

}  // namespace

double zhuBridsonRadiusOverR(double Rr) {
    const int n = 16;  // midpoint quadrature over the lattice cell [−1, 1]² (units of r)
    double total = 0;
    for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
            double sum;
            V3 m;
            latticeSums(Rr, -1 + (a + 0.5) * 2 / n, -1 + (b + 0.5) * 2 / n, 1, true, sum, m);
            total += (m / sum).length();
        }
    return total / (n * n);
}

openvdb::FloatGrid::Ptr buildZhuBridsonSurface(const ParticleView& p, double dx, double halfWidth, double R,
                                               const std::vector<Aabb>& tanks, StageTimer* stages) {
    const double rbar = zhuBridsonRadiusOverR(R / p.radius) * p.radius;
    // A lone drop's surface lies r̄ from its centre, a face's r beyond the outer centres. φ is not a distance
    // (|∇φ| ≈ 0.5–1 near a face, flat −r̄ inside); the pipeline redistances it.
    return field_surface::buildFieldSurface(
        p, dx, halfWidth, R, std::max(rbar, p.radius), tanks,
        [&](const CellIndex& cells, const openvdb::MaskGrid& mask, const std::vector<char>&, float wideBand) {
            return rasterisePhi(cells, mask, R, rbar, wideBand);
        },
        stages);
}

}  // namespace swirl
