#include "fluid/kernel.h"

#include <gtest/gtest.h>

#include <random>

using namespace swirl;

namespace {
// Σ_k W(x_k) ΔV over a lattice of spacing h/40 around the origin: the midpoint rule converges as
// O(Δ²), so 1e-3 is a comfortable bound for the normalisation.
double latticeIntegral(int dim) {
    CubicSplineKernel k(Real(1.0), dim);
    const double d = 1.0 / 40;
    const int n = 41;
    double sum = 0;
    for (int i = -n; i <= n; ++i)
        for (int j = -n; j <= n; ++j)
            for (int l = (dim == 3 ? -n : 0); l <= (dim == 3 ? n : 0); ++l)
                sum += k.W(Vec3(Real(i * d), Real(j * d), Real(l * d)));
    return sum * (dim == 3 ? d * d * d : d * d);
}
}  // namespace

TEST(CubicSplineKernel, IntegratesToOneIn3D) { EXPECT_NEAR(latticeIntegral(3), 1.0, 1e-3); }
TEST(CubicSplineKernel, IntegratesToOneIn2D) { EXPECT_NEAR(latticeIntegral(2), 1.0, 1e-3); }

TEST(CubicSplineKernel, VanishesAtAndBeyondSupportRadius) {
    for (int dim : {2, 3}) {
        CubicSplineKernel k(Real(0.04), dim);
        EXPECT_EQ(k.W(Real(0.04)), 0);
        EXPECT_EQ(k.W(Real(0.05)), 0);
        EXPECT_EQ(k.gradW(Vec3(0.04f, 0, 0)).norm(), 0);
        EXPECT_EQ(k.gradW(Vec3(0.03f, 0.03f, 0)).norm(), 0);
        EXPECT_GT(k.W(Real(0.0399)), 0);
        EXPECT_EQ(k.gradW(Vec3::Zero()).norm(), 0);  // no direction at r = 0
    }
}

TEST(CubicSplineKernel, GradientIsAntisymmetricAndPointsInward) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-0.04f, 0.04f);
    for (int dim : {2, 3}) {
        CubicSplineKernel k(Real(0.04), dim);
        for (int t = 0; t < 1000; ++t) {
            const Vec3 x(u(rng), u(rng), dim == 3 ? u(rng) : 0.f);
            EXPECT_EQ(k.gradW(x), -k.gradW(Vec3(-x)));
            if (x.norm() < 0.039f && x.norm() > 1e-4f) {
                EXPECT_LT(k.gradW(x).dot(x), 0);  // W decreases outward
            }
        }
    }
}

TEST(CubicSplineKernel, GradientMatchesFiniteDifferences) {
    CubicSplineKernel k(1.0, 3);
    for (double r : {0.1, 0.3, 0.49, 0.51, 0.7, 0.95}) {
        const double eps = 1e-3;
        const double fd = (k.W(Real(r + eps)) - k.W(Real(r - eps))) / (2 * eps);
        EXPECT_NEAR(k.gradW(Vec3(Real(r), 0, 0))[0], fd, 2e-3 * k.W0()) << "r = " << r;
    }
}
