// A Vec3 of floats in the low three lanes of an SSE register (lane 3 zero), for neighbour loops whose pairs
// are a few Vec3 operations each: one masked load, one subtraction or FMA per Vec3 instead of three scalar
// ones. Available with AVX-512VL and FMA in the float build (SWIRL_SIMD_VEC3); callers keep a scalar form.
//
// Contract: load reads exactly the 12 bytes of the Vec3 (no read past the end of an array) and sets lane 3
// to zero; store returns lanes 0–2 as a Vec3.
#pragma once

#include "fluid/types.h"

#if defined(__AVX512VL__) && defined(__FMA__) && !defined(SWIRL_DOUBLE)
#include <immintrin.h>
#define SWIRL_SIMD_VEC3 1

namespace swirl::simd {

inline __m128 load(const Vec3& p) { return _mm_maskz_loadu_ps(0x7, p.data()); }
inline Vec3 store(__m128 a) {
    alignas(16) float f[4];
    _mm_store_ps(f, a);
    return Vec3(f[0], f[1], f[2]);
}
// (y, z, x): a × b = rot(a ⊙ rot(b) − rot(a) ⊙ b), so a sum of cross products needs one rotation at the end.
inline __m128 rot(__m128 a) { return _mm_permute_ps(a, _MM_SHUFFLE(3, 0, 2, 1)); }
}  // namespace swirl::simd
#endif
