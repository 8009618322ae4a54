#include "test_util.h"

#include <gtest/gtest.h>

using namespace swirl;

namespace {

// A closed tank filled to its walls with a lattice at spacing 2r.
BuiltScene filledTank(int dim) {
    const double r = dim == 3 ? 0.01 : 0.005, L = dim == 3 ? 0.2 : 0.3;
    Json lo = dim == 3 ? Json::array({0, 0, 0}) : Json::array({0, 0});
    Json hi = dim == 3 ? Json::array({L, L, L}) : Json::array({L, L});
    return test::buildFromJson({
        {"simulation", {{"dimension", dim}, {"particle_radius", r}}},
        {"fluid", {{"blocks", Json::array({{{"min", lo}, {"max", hi}}})}}},
        {"boundaries", Json::array({{{"min", lo}, {"max", hi}}})},
    });
}

struct DensityErrors {
    double interiorMax = 0, wallMax = 0;
    std::size_t interior = 0, wall = 0;
};

DensityErrors measure(Simulation& sim) {
    sim.updateNeighborhoods();
    sim.computeDensities();
    DensityErrors e;
    const auto& rho = sim.fluid().get<Real>("density");
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
        const double err = std::abs(rho[i] / sim.restDensity() - 1.0);
        if (sim.boundaryNeighbors().count(i) == 0) {
            e.interiorMax = std::max(e.interiorMax, err);
            ++e.interior;
        } else {
            e.wallMax = std::max(e.wallMax, err);
            ++e.wall;
        }
    }
    return e;
}

}  // namespace

class LatticeDensity : public ::testing::TestWithParam<int> {};

// The lattice sum of the cubic spline at spacing h/2 is 1/(2r)^d to within 0.09 % (2D) and 0.003 % (3D).
TEST_P(LatticeDensity, InteriorEqualsRestDensityWithinPointOnePercent) {
    BuiltScene s = filledTank(GetParam());
    const DensityErrors e = measure(*s.simulation);
    ASSERT_GT(e.interior, 10u);
    EXPECT_LT(e.interiorMax, 1e-3);
}

// Akinci boundary particles, placed at the calibrated offset (fluid/boundary.h), make up for the
// missing fluid next to walls and in corners.
TEST_P(LatticeDensity, NextToAkinciWallWithinOnePercent) {
    BuiltScene s = filledTank(GetParam());
    const DensityErrors e = measure(*s.simulation);
    ASSERT_GT(e.wall, 10u);
    EXPECT_LT(e.wallMax, 1e-2);
}

INSTANTIATE_TEST_SUITE_P(Dimensions, LatticeDensity, ::testing::Values(2, 3),
                         [](const auto& info) { return std::to_string(info.param) + "D"; });

TEST(BoundaryVolume, FlatWallSampleVolumeIsInverseKernelSum) {
    // ψ_b = 1/Σ_k W_bk (Akinci et al. 2012). On an infinite plane sampled at spacing 2r, ψ = 1 / Σ_k W_bk is the same for every interior sample,
    // and smaller at edges and corners of a box than in the middle of a face (more neighbors there).
    BuiltScene s = filledTank(3);
    const auto& sim = *s.simulation;
    const auto& psi = sim.boundary().get<Real>("volume");
    const auto& xb = sim.boundary().get<Vec3>("x");
    double faceMid = 0, corner = 1e9;
    for (std::size_t b = 0; b < sim.boundary().size(); ++b) {
        const Vec3 p = xb[b];
        const Vec3 c(0.1f, 0.1f, 0.1f);
        if (std::abs(p[0] - c[0]) < 0.011f && std::abs(p[2] - c[2]) < 0.011f) faceMid = std::max(faceMid, double(psi[b]));
        corner = std::min(corner, double(psi[b]));
    }
    EXPECT_GT(faceMid, 0);
    EXPECT_LT(corner, faceMid);
    // ψ_b against 1/Σ_k W_bk summed here by brute force over every sample (the solver's sum runs over its cell
    // grid): float sums of ~50 terms in another order, round-off 1e-6; bound 1e-5.
    const CubicSplineKernel& W = sim.kernel();
    double worst = 0;
    for (std::size_t b = 0; b < sim.boundary().size(); ++b) {
        double sum = 0;
        for (std::size_t k = 0; k < sim.boundary().size(); ++k)
            if ((xb[b] - xb[k]).norm() < W.supportRadius()) sum += double(W.W(xb[b] - xb[k]));
        worst = std::max(worst, std::abs(double(psi[b]) * sum - 1.0));
    }
    std::printf("measured: max |psi * sum W - 1| over %zu samples: %.2e\n", sim.boundary().size(), worst);
    EXPECT_LT(worst, 1e-5);
}
