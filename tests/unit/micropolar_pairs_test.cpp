// The micropolar pair sums (fluid/effects/micropolar_pairs.h): the form the model runs (SIMD where the build
// has AVX-512VL and FMA) against the scalar reference, on a random cloud with brute-force neighbour lists.
#include "fluid/effects/micropolar_pairs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using namespace swirl;

namespace {

struct Cloud {
    std::vector<Vec3> x, v, w;
    std::vector<Real> invRho;
    std::vector<std::vector<Index>> neighbors;
    std::vector<std::vector<Real>> gradFactors, kernelValues;
};

// 2,000 particles in a 0.2 m cube, r ≈ 1 cm spacing, h = 4 cm; v ~ 1 m/s, ω ~ 10 1/s, ρ within ±5 % of 1000.
Cloud randomCloud(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    std::normal_distribution<float> n(0.f, 1.f);
    Cloud c;
    const std::size_t count = 2000;
    for (std::size_t i = 0; i < count; ++i) {
        c.x.push_back(Real(0.2) * Vec3(u(rng), u(rng), u(rng)));
        c.v.push_back(Vec3(n(rng), n(rng), n(rng)));
        c.w.push_back(Real(10) * Vec3(n(rng), n(rng), n(rng)));
        c.invRho.push_back(Real(1) / (Real(1000) * (Real(0.95) + Real(0.1) * u(rng))));
    }
    const Real h = Real(0.04);
    c.neighbors.resize(count), c.gradFactors.resize(count), c.kernelValues.resize(count);
    for (std::size_t i = 0; i < count; ++i)
        for (std::size_t j = 0; j < count; ++j) {
            const Real d = (c.x[i] - c.x[j]).norm();
            if (j == i || d >= h) continue;
            const Real q = d / h;
            c.neighbors[i].push_back(Index(j));
            c.gradFactors[i].push_back(-Real(3e6) * (1 - q) * (1 - q));  // ∇W points from j to i, scaled like the cubic spline's
            c.kernelValues[i].push_back(Real(4e4) * (1 - q) * (1 - q) * (1 - q));
        }
    return c;
}

MicropolarPairInput input(const Cloud& c, std::size_t i) {
    return {c.x.data(), c.v.data(), c.w.data(), c.invRho.data(), c.neighbors[i].data(), c.gradFactors[i].data(),
            c.kernelValues[i].data(), Index(c.neighbors[i].size())};
}

// The size of a sum's terms: Σ of the terms' norms, computed with the reference's expressions.
template <bool Symmetric>
MicropolarFluidSums termScales(const Cloud& c, std::size_t i) {
    MicropolarFluidSums s;
    const Real ii = c.invRho[i];
    for (std::size_t n = 0; n < c.neighbors[i].size(); ++n) {
        const Index j = c.neighbors[i][n];
        const Vec3 g = c.gradFactors[i][n] * (c.x[i] - c.x[j]);
        const Vec3 a = Symmetric ? Vec3(c.w[i] * (ii * ii) + c.w[j] * (c.invRho[j] * c.invRho[j])) : Vec3(c.invRho[j] * (c.w[i] - c.w[j]));
        s.linear += Vec3::Constant(a.norm() * g.norm());
        s.curl += Vec3::Constant((c.v[i] - c.v[j]).norm() * g.norm());
        s.smooth += Vec3::Constant((ii + c.invRho[j]) * c.kernelValues[i][n] * (c.w[j] - c.w[i]).norm());
    }
    return s;
}

template <bool Symmetric>
void expectSameSums(const Cloud& c) {
#ifndef SWIRL_SIMD_VEC3
    GTEST_SKIP() << "this build has only the scalar form";
#endif
    // Float rounding: each term carries ~3 ulps (products and the cross's difference), the sums ~30 terms in
    // another order: 30 × 3 × 6e-8 ≈ 5e-6 of the terms' total at worst, usually far less.
    const double tolerance = 1e-5;
    double worst = 0;
    for (std::size_t i = 0; i < c.x.size(); ++i) {
        ASSERT_GT(c.neighbors[i].size(), 5u);
        const MicropolarFluidSums a = micropolarFluidPairSums<true, Symmetric>(input(c, i), i);
        const MicropolarFluidSums b = micropolarFluidPairSumsScalar<true, Symmetric>(input(c, i), i);
        const MicropolarFluidSums scale = termScales<Symmetric>(c, i);
        for (int k = 0; k < 3; ++k) {
            worst = std::max(worst, std::abs(double(a.linear[k] - b.linear[k])) / scale.linear[k]);
            worst = std::max(worst, std::abs(double(a.curl[k] - b.curl[k])) / scale.curl[k]);
            worst = std::max(worst, std::abs(double(a.smooth[k] - b.smooth[k])) / scale.smooth[k]);
        }
        const MicropolarFluidSums noSmoothing = micropolarFluidPairSums<false, Symmetric>(input(c, i), i);
        EXPECT_EQ(noSmoothing.smooth, Vec3::Zero());
        EXPECT_EQ(noSmoothing.curl, a.curl);
        // The DFSPH factor's sums, against Σ ∇W_ij and Σ |∇W_ij|² in double, in both forms; the model's sums
        // do not change for them.
        const MicropolarFluidSums fa = micropolarFluidPairSums<true, Symmetric, true>(input(c, i), i);
        const MicropolarFluidSums fb = micropolarFluidPairSumsScalar<true, Symmetric, true>(input(c, i), i);
        EXPECT_EQ(fa.linear, a.linear);
        EXPECT_EQ(fa.curl, a.curl);
        EXPECT_EQ(fa.smooth, a.smooth);
        Vec3d gradient = Vec3d::Zero();
        double gradientSquared = 0, gradientScale = 0;
        for (std::size_t n = 0; n < c.neighbors[i].size(); ++n) {
            const Vec3d g = double(c.gradFactors[i][n]) * (c.x[i] - c.x[c.neighbors[i][n]]).cast<double>();
            gradient += g;
            gradientSquared += g.squaredNorm();
            gradientScale += g.norm();
        }
        for (const MicropolarFluidSums* f : {&fa, &fb}) {
            worst = std::max(worst, (f->gradient.cast<double>() - gradient).norm() / gradientScale);
            worst = std::max(worst, std::abs(double(f->gradientSquared) - gradientSquared) / gradientSquared);
        }
    }
    EXPECT_LT(worst, tolerance);
}

}  // namespace

TEST(MicropolarPairs, TheModelsSumsEqualTheScalarReferenceToRoundingSymmetricCurl) { expectSameSums<true>(randomCloud(1)); }

TEST(MicropolarPairs, TheModelsSumsEqualTheScalarReferenceToRoundingDifferenceCurl) { expectSameSums<false>(randomCloud(2)); }
