#include "app/output/zhu_bridson_surface.h"

#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/FastSweeping.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>

namespace swirl {

namespace {

using openvdb::Coord;
using V3 = openvdb::Vec3d;  // swirl::Vec3d is Eigen's
using LeafRange = openvdb::tree::LeafManager<openvdb::FloatTree>::LeafRange;

// Zhu & Bridson's kernel k(s) = max(0, 1 − s²)³ of s² = |d|² / R²: smooth, compact, no square root.
double kernel(double s2) { return s2 < 1 ? (1 - s2) * (1 - s2) * (1 - s2) : 0; }

// Particles binned in cubic cells of side R: a ball of radius R meets the 3³ cells around its centre's.
class CellIndex {
public:
    CellIndex(const ParticleView& p, double R) : p_(p), R_(R) {
        std::vector<std::pair<Coord, std::uint32_t>> e(p.size);
        for (std::size_t i = 0; i < p.size; ++i) e[i] = {cellOf(position(i)), std::uint32_t(i)};
        tbb::parallel_sort(e.begin(), e.end());  // by cell, then index: reproducible summation order
        for (std::size_t k = 0; k < e.size(); ++k) {
            if (k == 0 || e[k].first != e[k - 1].first) cells_.push_back(e[k].first), begin_.push_back(k);
            order_.push_back(e[k].second);
        }
        begin_.push_back(e.size());
    }
    V3 position(std::size_t i) const { return V3(p_.position[i][0], p_.position[i][1], p_.position[i][2]); }
    // Calls f(i, |x_i − x|² / R², x_i − x) for every particle within R of x.
    template <class F>
    void forEachNear(const V3& x, F&& f) const {
        const Coord c = cellOf(x);
        for (int a = -1; a <= 1; ++a)
            for (int b = -1; b <= 1; ++b)
                for (int d = -1; d <= 1; ++d) {
                    const auto it = std::lower_bound(cells_.begin(), cells_.end(), c + Coord(a, b, d));
                    if (it == cells_.end() || *it != c + Coord(a, b, d)) continue;
                    const std::size_t ci = std::size_t(it - cells_.begin());
                    for (std::size_t k = begin_[ci]; k < begin_[ci + 1]; ++k) {
                        const V3 dx = position(order_[k]) - x;
                        const double s2 = dx.lengthSqr() / (R_ * R_);
                        if (s2 < 1) f(order_[k], s2, dx);
                    }
                }
    }

private:
    Coord cellOf(const V3& x) const {
        return Coord(int(std::floor(x[0] / R_)), int(std::floor(x[1] / R_)), int(std::floor(x[2] / R_)));
    }
    const ParticleView& p_;
    double R_;
    std::vector<Coord> cells_;
    std::vector<std::size_t> begin_;
    std::vector<std::uint32_t> order_;
};

// Σ_j k(|x_j − x|² / R²) and Σ_j k (x_j − x) over the resting lattice of spacing 2r, outer layer at z = 0 when
// halfSpace (else the full lattice), for x = (u, v, h) in units of r.
void latticeSums(double Rr, double u, double v, double h, bool halfSpace, double& sum, V3& moment) {
    const int n = int(std::ceil(Rr / 2)) + 2;
    sum = 0;
    moment = V3(0.0);
    for (int i = -n; i <= n; ++i)
        for (int j = -n; j <= n; ++j)
            for (int k = -n; k <= (halfSpace ? 0 : n); ++k) {
                const V3 d(2 * i - u, 2 * j - v, 2 * k - h);
                const double w = kernel(d.lengthSqr() / (Rr * Rr));
                sum += w;
                moment += w * d;
            }
}

// The kernel sum at a particle of the full resting lattice (itself included).
double fullLatticeSum(double Rr) {
    double sum;
    V3 m;
    latticeSums(Rr, 0, 0, 0, false, sum, m);
    return sum;
}

// Seeds the band: the voxels of particles whose kernel sum is below 90 % of the full lattice's, i.e. those
// missing neighbours on some side (the outer layer of a resting block has about half; interior ones 100 %
// up to compression), then dilated by `voxels` so that the mask covers the surface's band on both sides.
openvdb::MaskGrid::Ptr bandMask(const ParticleView& p, const CellIndex& cells, const openvdb::math::Transform& xf,
                                double Rr, int voxels) {
    const double threshold = 0.9 * fullLatticeSum(Rr);
    std::vector<char> seed(p.size, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, p.size), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            double sum = 0;
            cells.forEachNear(cells.position(i), [&](std::uint32_t, double s2, const V3&) { sum += kernel(s2); });
            seed[i] = sum < threshold;
        }
    });
    auto mask = openvdb::MaskGrid::create(false);
    mask->setTransform(xf.copy());
    auto acc = mask->getAccessor();
    for (std::size_t i = 0; i < p.size; ++i)
        if (seed[i]) acc.setValueOn(xf.worldToIndexCellCentered(cells.position(i)));
    openvdb::tools::dilateActiveValues(mask->tree(), voxels, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::IGNORE_TILES);
    return mask;
}

// φ(x) = |x − x̄(x)| − r̄ (the header's formula) at every mask voxel, clamped to ±band; +band where no particle
// is within R (the distance there exceeds R − r̄ > 0).
openvdb::FloatGrid::Ptr rasterisePhi(const CellIndex& cells, const openvdb::MaskGrid& mask, double rbar, float band) {
    auto grid = openvdb::FloatGrid::create(band);
    grid->setTransform(mask.transform().copy());
    grid->tree().topologyUnion(mask.tree());
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
    const openvdb::math::Transform& xf = grid->transform();
    tbb::parallel_for(leaves.leafRange(), [&](const LeafRange& range) {
        for (auto leaf = range.begin(); leaf; ++leaf)
            for (auto v = leaf->beginValueOn(); v; ++v) {
                const V3 x = xf.indexToWorld(v.getCoord());
                double sum = 0;
                V3 moment(0.0);
                cells.forEachNear(x, [&](std::uint32_t, double s2, const V3& d) {
                    const double w = kernel(s2);
                    sum += w;
                    moment += w * d;
                });
                const double phi = sum > 0 ? (moment / sum).length() - rbar : band;
                v.setValue(float(std::clamp(phi, -double(band), double(band))));
            }
    });
    return grid;
}

// Keeps the voxels within `band` of the zero crossing active; the rest become ±band, signs filled inwards.
void trimToBand(openvdb::FloatGrid& grid, float band) {
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid.tree());
    tbb::parallel_for(leaves.leafRange(), [&](const LeafRange& range) {
        for (auto leaf = range.begin(); leaf; ++leaf)
            for (openvdb::Index i = 0; i < openvdb::FloatTree::LeafNodeType::SIZE; ++i) {
                const float phi = leaf->getValue(i);
                if (leaf->isValueOn(i) && std::abs(phi) >= band) leaf->setValueOff(i, phi < 0 ? -band : band);
            }
    });
    openvdb::tools::changeLevelSetBackground(grid.tree(), band);
    openvdb::tools::signedFloodFill(grid.tree());
    openvdb::tools::pruneLevelSet(grid.tree());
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

openvdb::FloatGrid::Ptr buildZhuBridsonSurface(const ParticleView& p, double dx, double halfWidth, double R) {
    const float band = float(halfWidth * dx);
    const double Rr = R / p.radius;
    const double rbar = zhuBridsonRadiusOverR(Rr) * p.radius;
    openvdb::FloatGrid::Ptr grid;
    if (p.size == 0) {
        grid = openvdb::createLevelSet<openvdb::FloatGrid>(dx, halfWidth);
    } else {
        const CellIndex cells(p, R);
        const auto xf = openvdb::math::Transform::createLinearTransform(dx);
        // Outwards the mask must reach r̄ (a lone drop) or r (a face) plus the band beyond a seed's voxel.
        const int voxels = int(std::ceil((std::max(rbar, p.radius) + halfWidth * dx) / dx)) + 1;
        const auto mask = bandMask(p, cells, *xf, Rr, voxels);
        const auto raw = rasterisePhi(cells, *mask, rbar, band);
        // φ is not a distance (|∇φ| ≈ 0.5–1 near a face, flat −r̄ inside): fast sweeping (Zhao 2005) solves
        // |∇φ| = 1 from the zero crossing over the active voxels, without moving the crossing.
        grid = openvdb::tools::sdfToSdf(*raw, 0.f, 1);
        trimToBand(*grid, band);
    }
    grid->setName("surface");
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    return grid;
}

}  // namespace swirl
