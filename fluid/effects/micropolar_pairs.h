// The micropolar model's fluid–fluid neighbour sums of one particle i (micropolar.h, eqs. 7–9), in one pass
// over its neighbour list:
//   linear  symmetric:  Σ_j (ω_i/ρ_i² + ω_j/ρ_j²) × ∇W_ij      difference: Σ_j (1/ρ_j) (ω_i − ω_j) × ∇W_ij
//   curl    Σ_j (v_i − v_j) × ∇W_ij
//   smooth  Σ_j (1/ρ_i + 1/ρ_j) (ω_j − ω_i) W_ij
// and, with `Factors`, the two sums of the DFSPH factor α_i over the same pairs (dfsph.h, DfsphSolver::factor):
//   gradient Σ_j ∇W_ij,  gradientSquared Σ_j |∇W_ij|²
// with ∇W_ij = f_ij (x_i − x_j) (the neighbour list's gradient factors). The caller applies the mass m
// (and ½ m for smooth).
//
// Contract: both functions compute the same sums; they differ only in rounding (the SIMD form fuses each
// product into its accumulator, sums even and odd pairs apart and leaves the cross products' last rotation to
// the end), by at most ~1e-5 of the sum of the terms' magnitudes (tests/unit/micropolar_pairs_test.cpp).
// `micropolarFluidPairSums` is the one the model calls: with AVX-512VL and FMA (float build) it holds a
// Vec3 in one 128-bit half of a 256-bit register and takes two pairs per iteration: a pair costs a third of
// the scalar form's instructions (docs/performance.md, "Micropolar overhead").
#pragma once

#include "fluid/simd_vec3.h"

namespace swirl {

struct MicropolarFluidSums {
    Vec3 linear = Vec3::Zero();
    Vec3 curl = Vec3::Zero();
    Vec3 smooth = Vec3::Zero();
    Vec3 gradient = Vec3::Zero();  // with Factors only
    Real gradientSquared = 0;      // with Factors only
};

// One particle's neighbour list and the fields the sums read.
struct MicropolarPairInput {
    const Vec3 *x, *v, *w;  // positions m, velocities m/s, microrotation 1/s
    const Real* invRho;     // 1/ρ, m³/kg
    const Index* neighbors;
    const Real* gradFactors;   // f_ij, ∇W_ij = f_ij (x_i − x_j)
    const Real* kernelValues;  // W_ij (read only with Smoothing)
    Index count;
};

// The reference form, one Eigen expression per sum.
template <bool Smoothing, bool Symmetric, bool Factors = false>
MicropolarFluidSums micropolarFluidPairSumsScalar(const MicropolarPairInput& in, std::size_t i) {
    const Vec3 *x = in.x, *v = in.v, *w = in.w;
    const Real ii = in.invRho[i];
    const Vec3 xi = x[i], vi = v[i], wi = w[i], wri = wi * (ii * ii);
    MicropolarFluidSums s;
    for (Index n = 0; n < in.count; ++n) {
        const Index j = in.neighbors[n];
        const Vec3 g = in.gradFactors[n] * (xi - x[j]);
        const Vec3 wj = w[j];
        const Real ij = in.invRho[j];
        if constexpr (Symmetric)
            s.linear += (wri + (ij * ij) * wj).cross(g);
        else
            s.linear += ij * (wi - wj).cross(g);
        s.curl += (vi - v[j]).cross(g);
        if constexpr (Smoothing) s.smooth += ((ii + ij) * in.kernelValues[n]) * (wj - wi);
        if constexpr (Factors) {
            s.gradient += g;
            s.gradientSquared += g.squaredNorm();
        }
    }
    return s;
}

#ifdef SWIRL_SIMD_VEC3
namespace micropolar_simd {
using simd::load;
using simd::rot;
using simd::store;
// Two Vec3 (or two scalars) side by side: a in lanes 0–3, b in lanes 4–7.
inline __m256 load(const Vec3& a, const Vec3& b) { return _mm256_insertf128_ps(_mm256_castps128_ps256(load(a)), load(b), 1); }
inline __m256 broadcast(float a, float b) { return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_set1_ps(a)), _mm_set1_ps(b), 1); }
inline __m256 both(__m128 a) { return _mm256_insertf128_ps(_mm256_castps128_ps256(a), a, 1); }
inline __m256 rot(__m256 a) { return _mm256_permute_ps(a, _MM_SHUFFLE(3, 0, 2, 1)); }
inline __m128 halves(__m256 a) { return _mm_add_ps(_mm256_castps256_ps128(a), _mm256_extractf128_ps(a, 1)); }
}  // namespace micropolar_simd

// Two pairs per iteration, one in each 128-bit half of a 256-bit register.
template <bool Smoothing, bool Symmetric, bool Factors = false>
inline __attribute__((always_inline)) MicropolarFluidSums micropolarFluidPairSums(const MicropolarPairInput& in, std::size_t i) {
    using namespace micropolar_simd;
    const Real ii = in.invRho[i];
    const __m256 xi = both(load(in.x[i])), vi = both(load(in.v[i])), wi = both(load(in.w[i]));
    const __m256 wri = _mm256_mul_ps(wi, _mm256_set1_ps(ii * ii)), iiv = _mm256_set1_ps(ii);
    __m256 linear = _mm256_setzero_ps(), curl = _mm256_setzero_ps(), smooth = _mm256_setzero_ps();
    __m256 gradient = _mm256_setzero_ps(), gradientSquared = _mm256_setzero_ps();
    // Pairs n and m (m = n for the odd one out, with f and W zero in its upper half: it adds nothing there).
    auto pairs = [&](Index n, Index m, float upper) {
        const Index j = in.neighbors[n], k = in.neighbors[m];
        const __m256 g = _mm256_mul_ps(broadcast(in.gradFactors[n], upper * in.gradFactors[m]), _mm256_sub_ps(xi, load(in.x[j], in.x[k])));
        const __m256 gr = rot(g);
        const __m256 wj = load(in.w[j], in.w[k]);
        const __m256 ij = broadcast(in.invRho[j], in.invRho[k]);
        const __m256 a = Symmetric ? _mm256_fmadd_ps(_mm256_mul_ps(ij, ij), wj, wri) : _mm256_mul_ps(ij, _mm256_sub_ps(wi, wj));
        linear = _mm256_add_ps(linear, _mm256_fmsub_ps(a, gr, _mm256_mul_ps(rot(a), g)));
        const __m256 dv = _mm256_sub_ps(vi, load(in.v[j], in.v[k]));
        curl = _mm256_add_ps(curl, _mm256_fmsub_ps(dv, gr, _mm256_mul_ps(rot(dv), g)));
        if constexpr (Smoothing)
            smooth = _mm256_fmadd_ps(_mm256_mul_ps(_mm256_add_ps(iiv, ij), broadcast(in.kernelValues[n], upper * in.kernelValues[m])),
                                     _mm256_sub_ps(wj, wi), smooth);
        if constexpr (Factors) {
            gradient = _mm256_add_ps(gradient, g);
            gradientSquared = _mm256_fmadd_ps(g, g, gradientSquared);
        }
    };
    Index n = 0;
    for (; n + 1 < in.count; n += 2) pairs(n, n + 1, 1.f);
    if (n < in.count) pairs(n, n, 0.f);
    MicropolarFluidSums s;
    s.linear = store(rot(halves(linear)));
    s.curl = store(rot(halves(curl)));
    s.smooth = store(halves(smooth));
    if constexpr (Factors) {
        s.gradient = store(halves(gradient));
        s.gradientSquared = store(halves(gradientSquared)).sum();  // lane 3 is zero
    }
    return s;
}
#else
template <bool Smoothing, bool Symmetric, bool Factors = false>
inline __attribute__((always_inline)) MicropolarFluidSums micropolarFluidPairSums(const MicropolarPairInput& in, std::size_t i) {
    return micropolarFluidPairSumsScalar<Smoothing, Symmetric, Factors>(in, i);
}
#endif

}  // namespace swirl
