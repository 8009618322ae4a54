// The field surface's cell index (app/render/field_surface.h): a box yields exactly the particles of the cells
// it meets (grown by one cell), ordered by cell and then by index, whichever sort built the index (the counting
// sort of a compact cloud, or the comparison sort when one particle lies far from the rest), and each slot's
// position copy is its particle's position.
#include "app/render/field_surface.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>
#include <vector>

namespace {

using swirl::field_surface::CellIndex;
using swirl::field_surface::V3;
using openvdb::Coord;

constexpr double kR = 0.02;  // m, the cells' side

Coord cellOf(const V3& x) { return Coord(int(std::floor(x[0] / kR)), int(std::floor(x[1] / kR)), int(std::floor(x[2] / kR))); }
Coord cellOf(const swirl::Vec3& x) { return cellOf(V3(x[0], x[1], x[2])); }

std::vector<swirl::Vec3> cloud(bool farParticle) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.1, 0.1);
    std::vector<swirl::Vec3> x(3000);
    for (auto& p : x) p = swirl::Vec3(swirl::Real(u(rng)), swirl::Real(u(rng)), swirl::Real(u(rng)));
    if (farParticle) x[1234] = swirl::Vec3(500, -300, 700);  // its box has ~10¹⁶ cells
    return x;
}

// Every particle whose cell lies in [cellOf(lo) − 1, cellOf(hi) + 1], by (cell, index).
std::vector<std::uint32_t> bruteForce(const std::vector<swirl::Vec3>& x, const V3& lo, const V3& hi) {
    const Coord a = cellOf(lo) - Coord(1), b = cellOf(hi) + Coord(1);
    std::vector<std::tuple<Coord, std::uint32_t>> in;
    for (std::uint32_t i = 0; i < x.size(); ++i) {
        const Coord c = cellOf(x[i]);
        if (c.x() >= a.x() && c.y() >= a.y() && c.z() >= a.z() && c.x() <= b.x() && c.y() <= b.y() && c.z() <= b.z())
            in.emplace_back(c, i);
    }
    std::sort(in.begin(), in.end());
    std::vector<std::uint32_t> out;
    for (const auto& [c, i] : in) out.push_back(i);
    return out;
}

void expectBoxesMatchBruteForce(bool farParticle) {
    const std::vector<swirl::Vec3> x = cloud(farParticle);
    swirl::ParticleView view;
    view.size = x.size(), view.position = x.data(), view.radius = 0.005;
    const CellIndex cells(view, kR);
    for (std::size_t k = 0; k < x.size(); ++k) ASSERT_EQ(cells.slotPosition(k), cells.position(cells.order()[k]));
    const V3 boxes[][2] = {{V3(-0.03, -0.01, 0.0), V3(0.01, 0.02, 0.05)},
                           {V3(0.09, 0.09, 0.09), V3(0.09, 0.09, 0.09)},
                           {V3(-0.2, -0.2, -0.2), V3(0.2, 0.2, 0.2)},
                           {V3(499.99, -300.01, 699.99), V3(500.01, -299.99, 700.01)}};
    for (const auto& box : boxes) {
        std::vector<std::uint32_t> got;
        cells.forEachInBox(box[0], box[1], [&](std::uint32_t i) { got.push_back(i); });
        const auto want = bruteForce(x, box[0], box[1]);
        EXPECT_EQ(got, want) << "box from " << box[0] << " to " << box[1];
    }
}

TEST(CellIndex, ABoxYieldsTheParticlesOfTheCellsItMeetsByCellThenIndexInACompactCloud) {
    expectBoxesMatchBruteForce(false);
}

TEST(CellIndex, ABoxYieldsTheParticlesOfTheCellsItMeetsByCellThenIndexWithOneParticleFarAway) {
    expectBoxesMatchBruteForce(true);
}

}  // namespace
