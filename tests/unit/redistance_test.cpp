// redistanceNarrowBand (app/render/redistance.h): a level set that is not a distance becomes one within the band,
// its zero crossing stays where it was, an active region that ends inside gets no surface there, and the result
// does not depend on the thread count.
#include "app/render/redistance.h"

#include <openvdb/openvdb.h>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <map>

namespace {

const bool kVdbReady = (openvdb::initialize(), true);

constexpr double kVoxel = 0.01;         // h, m
constexpr double kSphereRadius = 0.2;   // m: 20 voxels
constexpr float kBand = 0.035f;         // m: 3.5 voxels, what the surface builder asks for

// φ = s(x)·(|x| − R): the sphere's crossing with a gradient that is not 1 and varies around it (s from 0.5 to
// 1.5 on the sphere), on the voxels within `outer` (m) outside and `inner` (m) inside of the sphere; the rest inactive.
openvdb::FloatGrid::Ptr scaledSphere(double outer, double inner) {
    auto g = openvdb::FloatGrid::create(kBand);
    g->setTransform(openvdb::math::Transform::createLinearTransform(kVoxel));
    auto acc = g->getAccessor();
    const int n = int(std::ceil((kSphereRadius + outer) / kVoxel)) + 1;
    for (int i = -n; i <= n; ++i)
        for (int j = -n; j <= n; ++j)
            for (int k = -n; k <= n; ++k) {
                const double x = i * kVoxel, y = j * kVoxel, z = k * kVoxel;
                const double d = std::sqrt(x * x + y * y + z * z) - kSphereRadius;
                if (d > outer || d < -inner) continue;
                const double s = 1.0 + 0.5 * x / kSphereRadius;
                acc.setValue(openvdb::Coord(i, j, k), float(s * d));
            }
    return g;
}

double exactDistance(const openvdb::Coord& c) {
    return std::sqrt(double(c.x() * c.x() + c.y() * c.y() + c.z() * c.z())) * kVoxel - kSphereRadius;
}

}  // namespace

// The zero crossings along every grid line: for each pair of face neighbours of opposite sign, where the linear
// interpolation of φ between them vanishes (a fraction of the voxel), keyed by the pair.
std::map<std::pair<openvdb::Coord, int>, double> crossings(const openvdb::FloatGrid& g) {
    std::map<std::pair<openvdb::Coord, int>, double> out;
    auto acc = g.getConstAccessor();
    for (auto v = g.cbeginValueOn(); v; ++v)
        for (int axis = 0; axis < 3; ++axis) {
            openvdb::Coord n = v.getCoord();
            n[axis] += 1;
            const float a = *v, b = acc.getValue(n);
            if (acc.isValueOn(n) && (a < 0) != (b < 0)) out[{v.getCoord(), axis}] = a / (a - b);
        }
    return out;
}

TEST(RedistanceNarrowBand, ScaledSphereBecomesItsDistanceWithoutMovingItsCrossing) {
    auto g = scaledSphere(0.06, 0.06);
    const auto before = crossings(*g);
    swirl::redistanceNarrowBand(*g, kBand);
    const auto after = crossings(*g);
    ASSERT_EQ(before.size(), after.size());  // no crossing made or lost
    double moved = 0;
    for (const auto& [key, t] : before) moved = std::max(moved, std::abs(after.at(key) - t));
    double worst = 0, sum = 0;
    std::size_t n = 0;
    for (auto v = g->cbeginValueOn(); v; ++v) {
        const double exact = exactDistance(v.getCoord());
        if (std::abs(exact) >= kBand - kVoxel) continue;  // the band's edge is clamped to ±band
        worst = std::max(worst, std::abs(*v - exact)), sum += std::abs(*v - exact), ++n;
    }
    std::printf("crossing moved by at most %.3f h; distance error mean %.3f h, worst %.3f h\n", moved, sum / n / kVoxel,
                worst / kVoxel);
    // φ was off by up to 50 %. The voxels next to the crossing keep its first-order distance h / √(Σ 1/d_a²),
    // exact for a plane, so the crossing moves only by the sphere's curvature over a voxel (h / 2R = 1/40 voxel)
    // and the axes whose intercept lies beyond the neighbour: within a tenth of a voxel. The distances are
    // first order: the one-intercept case overestimates by up to (1 − 1/√3) h = 0.42 h.
    EXPECT_LT(moved, 0.1);
    EXPECT_LT(worst, 0.45 * kVoxel);
    EXPECT_LT(sum / n, 0.1 * kVoxel);
}

TEST(RedistanceNarrowBand, ActiveRegionEndingInsideGetsNoSurfaceThere) {
    // Only a shell is active: 6 voxels out, 8 voxels in. Where it ends inside, its voxels must stay deep
    // (≤ −band + the shell's own depth), never near zero.
    auto g = scaledSphere(0.06, 0.08);
    swirl::redistanceNarrowBand(*g, kBand);
    for (auto v = g->cbeginValueOn(); v; ++v)
        if (exactDistance(v.getCoord()) < -0.06) {
            EXPECT_LE(*v, -kBand + 1e-6f) << v.getCoord();
        }
}

TEST(RedistanceNarrowBand, SameResultOnOneAndTwoThreads) {
    auto one = scaledSphere(0.06, 0.06), two = one->deepCopy();
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        swirl::redistanceNarrowBand(*one, kBand);
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        swirl::redistanceNarrowBand(*two, kBand);
    }
    auto acc = two->getConstAccessor();
    std::size_t differ = 0;
    for (auto v = one->cbeginValueOn(); v; ++v) differ += *v != acc.getValue(v.getCoord());
    EXPECT_EQ(differ, 0u);
}
