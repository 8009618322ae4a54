#include "fluid/neighborhood.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

using namespace swirl;

namespace {

std::vector<Vec3> randomPoints(std::size_t n, int dim, double extent, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.f, float(extent));
    std::vector<Vec3> x(n);
    for (auto& p : x) p = Vec3(u(rng), u(rng), dim == 3 ? u(rng) : 0.f);
    return x;
}

void expectMatchesBruteForceOnGrid(const std::vector<Vec3>& x, const std::vector<Vec3>& targets, const GridSpec& spec,
                                   Real h, bool excludeSelf, bool markBlocks = false) {
    CellGrid grid;
    grid.build(spec, targets.data(), targets.size(), markBlocks);
    NeighborList list;
    const CubicSplineKernel kernel(h, 3);
    // With weights (a wall's ψ_b) the search also sums Σ_j w_j W_ij per query and keeps W_ij per pair. The sums
    // start as garbage: a query with nothing near (skipped through an empty block, too) must still get 0.
    std::vector<Real> weights(targets.size()), sums(x.size(), Real(1e30));
    for (std::size_t j = 0; j < targets.size(); ++j) weights[j] = Real(0.5) + Real(0.1) * Real(j % 7);
    findNeighbors(x.data(), x.size(), grid, h, excludeSelf, &kernel, list, weights.data(), sums.data(), true);
    ASSERT_EQ(list.particleCount(), x.size());
    std::size_t pairs = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        std::set<Index> expected;
        for (std::size_t j = 0; j < targets.size(); ++j)
            if ((!excludeSelf || j != i) && (x[i] - targets[j]).squaredNorm() < h * h) expected.insert(Index(j));
        std::set<Index> found(list.begin(i), list.end(i));
        ASSERT_EQ(found.size(), list.count(i)) << "duplicate neighbor of " << i;
        ASSERT_EQ(found, expected) << "particle " << i;
        // The stored gradient factor reproduces the kernel gradient of each pair.
        const Real* f = list.gradFactors(i);
        for (Index k = 0; k < list.count(i); ++k) {
            const Vec3 d = x[i] - targets[list.begin(i)[k]];
            // Both are float expressions of the same formula, arranged differently: equal to ~10 ulp of
            // the kernel's steepest gradient (at q = 1/3).
            const Real steepest = kernel.gradW(Vec3(h / 3, 0, 0)).norm();
            ASSERT_LE((f[k] * d - kernel.gradW(d)).norm(), 1e-6f * steepest);
            ASSERT_NEAR(list.kernelValues(i)[k], kernel.W(d.norm()), 1e-6f * kernel.W0());
        }
        // Float sums of the same terms in another order: ~1e-6 of the largest possible sum.
        double expectedSum = 0;
        for (Index j : expected) expectedSum += double(weights[j]) * double(kernel.W((x[i] - targets[j]).norm()));
        ASSERT_NEAR(sums[i], expectedSum, 1e-5 * (1 + expectedSum)) << "kernel sum of particle " << i;
        pairs += expected.size();
    }
    EXPECT_GT(pairs, x.size());  // the test has neighbors to find
}

// On grids with cells of h (3^d block) and of h/2 (5^d block with row pruning, the production grid).
void expectMatchesBruteForce(const std::vector<Vec3>& x, const std::vector<Vec3>& targets, const GridSpec& spec,
                             Real h, bool excludeSelf, bool markBlocks = false) {
    const int dim = spec.dims[2] == 1 ? 2 : 3;
    const Aabb box{spec.origin, spec.origin + Vec3d(spec.dims[0], spec.dims[1], dim == 3 ? spec.dims[2] : 0) * spec.cellSize};
    for (double fraction : {1.0, 0.5}) {
        SCOPED_TRACE("cell size " + std::to_string(fraction) + " h");
        expectMatchesBruteForceOnGrid(x, targets, GridSpec::covering(box, h * fraction, dim), h, excludeSelf, markBlocks);
    }
}

}  // namespace

class NeighborSearchTest : public ::testing::TestWithParam<int> {};

TEST_P(NeighborSearchTest, EqualsBruteForceForRandomPoints) {
    const int dim = GetParam();
    const Real h = 0.1f;
    const auto x = randomPoints(dim == 3 ? 3000 : 1500, dim, 1.0, 1);
    const GridSpec spec = GridSpec::covering({Vec3d::Zero(), Vec3d::Ones()}, h, dim);
    expectMatchesBruteForce(x, x, spec, h, true);
}

TEST_P(NeighborSearchTest, EqualsBruteForceAfterMortonSortAndMotion) {
    const int dim = GetParam();
    const Real h = 0.1f;
    auto x = randomPoints(2000, dim, 1.0, 2);
    const GridSpec spec = GridSpec::covering({Vec3d::Zero(), Vec3d::Ones()}, h, dim);
    std::vector<Index> order;
    std::vector<std::uint64_t> keys;
    mortonOrder(spec, x.data(), x.size(), order, keys);
    // The order is a permutation.
    std::vector<Index> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t k = 0; k < sorted.size(); ++k) ASSERT_EQ(sorted[k], k);
    std::vector<Vec3> permuted(x.size());
    for (std::size_t k = 0; k < x.size(); ++k) permuted[k] = x[order[k]];
    expectMatchesBruteForce(permuted, permuted, spec, h, true);
    // Move every particle by up to half a cell and search again on the same grid spec.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-0.05f, 0.05f);
    for (auto& p : permuted) p += Vec3(u(rng), u(rng), dim == 3 ? u(rng) : 0.f);
    expectMatchesBruteForce(permuted, permuted, spec, h, true);
}

TEST_P(NeighborSearchTest, StaysExactForParticlesOutsideTheGrid) {
    const int dim = GetParam();
    const Real h = 0.1f;
    auto x = randomPoints(1500, dim, 1.0, 4);
    for (std::size_t i = 0; i < 200; ++i) x[i] = x[i] * 1.6f - Vec3(0.3f, 0.3f, dim == 3 ? 0.3f : 0.f);
    // The grid covers only [0.2, 0.8]^d: most points are clamped into border cells.
    const GridSpec spec = GridSpec::covering({Vec3d::Constant(0.2), Vec3d::Constant(0.8)}, h, dim);
    expectMatchesBruteForce(x, x, spec, h, true);
}

TEST_P(NeighborSearchTest, FindsNeighborsInAnotherSet) {
    const int dim = GetParam();
    const Real h = 0.1f;
    const auto x = randomPoints(800, dim, 1.0, 5);
    const auto b = randomPoints(1200, dim, 1.0, 6);
    const GridSpec spec = GridSpec::covering({Vec3d::Zero(), Vec3d::Ones()}, h, dim);
    expectMatchesBruteForce(x, b, spec, h, false);
}

// Wall-like targets (a plane, a small cluster, points clamped in from beyond the grid) found through a grid whose
// occupied blocks are marked, as the walls' grid is: a query point in an unmarked block is skipped without a scan,
// so a block marked too narrowly (an axis not dilated, an edge cell missed) loses the pairs across its border.
TEST_P(NeighborSearchTest, SparseTargetsAreFoundThroughMarkedBlocks) {
    const int dim = GetParam();
    const Real h = 0.1f;
    const auto x = randomPoints(dim == 3 ? 3000 : 1500, dim, 1.0, 7);
    std::vector<Vec3> walls;
    for (float u = 0.f; u <= 1.f; u += 0.02f) {
        walls.emplace_back(u, 0.51f, 0.f);  // a wall across the middle (a plane in 3D)
        if (dim == 3)
            for (float w = 0.02f; w <= 1.f; w += 0.02f) walls.emplace_back(u, 0.51f, w);
    }
    for (int k = 0; k < 20; ++k) walls.emplace_back(0.23f + 0.003f * k, 0.87f, dim == 3 ? 0.64f : 0.f);  // a cluster
    walls.emplace_back(1.3f, 0.2f, dim == 3 ? 0.5f : 0.f);   // beyond the grid: clamped into its border cells
    walls.emplace_back(0.5f, -0.4f, dim == 3 ? 1.2f : 0.f);
    const GridSpec spec = GridSpec::covering({Vec3d::Zero(), Vec3d::Ones()}, h, dim);
    expectMatchesBruteForce(x, walls, spec, h, false, true);
}

INSTANTIATE_TEST_SUITE_P(Dimensions, NeighborSearchTest, ::testing::Values(2, 3),
                         [](const auto& info) { return std::to_string(info.param) + "D"; });
