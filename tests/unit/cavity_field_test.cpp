// The cavity post-processing recovers a known stream function: particles on a lattice carrying the
// velocity of ψ0 = −A sin(πx) sin(πy) (a single clockwise vortex, ψ = 0 on the walls).
#include "app/analysis/cavity_field.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace swirl;

TEST(CavityField, StreamFunctionAndVortexCentreOfAnAnalyticVortex) {
    const double A = 0.1, r = 0.01;
    ParticleData p;
    for (int i = 0; i < 50; ++i)
        for (int j = 0; j < 50; ++j) {
            const double x = r + 2 * r * i, y = r + 2 * r * j;
            p.x.push_back(Vec3(Real(x), Real(y), 0));
            // u = ∂ψ/∂y, v = −∂ψ/∂x
            p.v.push_back(Vec3(Real(-A * M_PI * std::sin(M_PI * x) * std::cos(M_PI * y)),
                               Real(A * M_PI * std::cos(M_PI * x) * std::sin(M_PI * y)), 0));
            p.density.push_back(1000);
        }
    const CubicSplineKernel kernel(Real(4 * r), 2);
    const CavityField f = sampleCavityField(p, kernel, Vec3d::Zero(), 1.0, 1.0, 64);
    const std::vector<VortexCentre> v = findVortexCentres(f);
    ASSERT_FALSE(v.empty());
    EXPECT_EQ(v.size(), 1u);  // no spurious extrema from the lattice
    EXPECT_NEAR(v[0].x, 0.5, 0.01);
    EXPECT_NEAR(v[0].y, 0.5, 0.01);
    EXPECT_EQ(v[0].sense, -1);
    // The truncated kernel next to the walls under-samples u there; the integral loses ~2 % (measured).
    EXPECT_NEAR(v[0].psi, -A, 0.05 * A);
    // Interior ψ against the exact field, away from the outermost particle rows.
    double worst = 0;
    for (int j = 8; j < 56; ++j)
        for (int i = 8; i < 56; ++i) {
            const double x = (i + 0.5) / 64, y = (j + 0.5) / 64;
            worst = std::max(worst, std::abs(f.at(f.streamFunction, i, j) + A * std::sin(M_PI * x) * std::sin(M_PI * y)));
        }
    EXPECT_LT(worst, 0.05 * A);
    const Image img = renderCavityField(f, 64);
    EXPECT_EQ(img.rgb.size(), 64u * 64u * 3u);
}
