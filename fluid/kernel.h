// Cubic spline kernel (Monaghan 1992), written with the support radius h (W = 0 for |x| >= h).
//
//   q = |x| / h,   W(q) = σ · { 6q³ − 6q² + 1        0 ≤ q ≤ ½
//                               2(1 − q)³           ½ < q ≤ 1
//                               0                   q > 1 }
//   σ = 8 / (π h³) in 3D, 40 / (7π h²) in 2D.
//
// 2D and 3D differ only in σ, so one kernel serves both; the dimension is chosen once by the scene.
#pragma once

#include "fluid/types.h"

#include <algorithm>
#include <cmath>

namespace swirl {

class CubicSplineKernel {
public:
    CubicSplineKernel() = default;
    CubicSplineKernel(Real supportRadius, int dimension) { reset(supportRadius, dimension); }

    void reset(Real supportRadius, int dimension) {
        const double pi = 3.14159265358979323846;
        const double h = supportRadius;
        h_ = supportRadius;
        invH_ = Real(1.0 / h);
        if (dimension == 2) {
            sigma_ = Real(40.0 / (7.0 * pi * h * h));
            gradSigma_ = Real(240.0 / (7.0 * pi * h * h));
        } else {
            sigma_ = Real(8.0 / (pi * h * h * h));
            gradSigma_ = Real(48.0 / (pi * h * h * h));
        }
        w0_ = sigma_;
    }

    Real supportRadius() const { return h_; }
    Real W0() const { return w0_; }

    Real W(Real r) const {
        const Real q = r * invH_;
        if (q <= Real(0.5)) {
            const Real q2 = q * q;
            return sigma_ * (Real(6) * q2 * q - Real(6) * q2 + Real(1));
        }
        if (q <= Real(1)) {
            const Real f = Real(1) - q;
            return sigma_ * Real(2) * f * f * f;
        }
        return Real(0);
    }
    Real W(const Vec3& x) const { return W(x.norm()); }

    // W of a distance given as its square, with selects instead of branches (vectorises).
    Real WFromSquared(Real r2) const { return sigma_ * shapeFromSquared(r2); }

    // W / σ of a distance given as its square: WFromSquared is σ times it, so a sum Σ σ · shape of stored shapes
    // rounds as the same sum of WFromSquared would.
    Real shapeFromSquared(Real r2) const {
        const Real q = std::sqrt(r2) * invH_;
        const Real q2 = q * q;
        const Real f = std::max(Real(1) - q, Real(0));
        const Real inner = Real(6) * q2 * q - Real(6) * q2 + Real(1);
        const Real outer = Real(2) * f * f * f;  // zero beyond the support
        const Real isInner = Real(q <= Real(0.5));
        return isInner * inner + (Real(1) - isInner) * outer;
    }
    Real sigma() const { return sigma_; }

    // f(|x|²) such that ∇W(x) = f · x. Stored per neighbor pair by the neighborhood search, so that the
    // solver loops need three multiplications per pair instead of a square root, a division and a
    // branch.
    Real gradFactor(Real r2) const {
        // dW/dq / (r h): for q ≤ ½ this is σ'(3q − 2)/h², for q > ½ it is −σ'(1 − q)²/(q h²). Written
        // with selects rather than branches so that the loop over a neighbor list vectorises.
        const Real q = std::sqrt(r2) * invH_;
        const Real c = gradSigma_ * invH_ * invH_;
        const Real f = Real(1) - q;
        const Real qSafe = std::max(q, Real(1e-9));
        const Real inner = c * (Real(3) * q - Real(2));
        const Real outer = -c * f * f / qSafe;  // finite for every q, so the masks below may multiply it
        const Real isInner = Real(q <= Real(0.5));
        const Real inSupport = Real((q <= Real(1)) & (q >= Real(1e-9)));
        return inSupport * (isInner * inner + (Real(1) - isInner) * outer);
    }

    // ∇W with respect to the first particle's position, for x = x_i − x_j.
    Vec3 gradW(const Vec3& x) const {
        const Real r2 = x.squaredNorm();
        const Real r = std::sqrt(r2);
        const Real q = r * invH_;
        if (q > Real(1) || r < Real(1e-9) * h_) return Vec3::Zero();
        // dW/dq · (1 / (r h)), so that gradW = factor · x.
        Real dWdq;
        if (q <= Real(0.5)) {
            dWdq = gradSigma_ * q * (Real(3) * q - Real(2));
        } else {
            const Real f = Real(1) - q;
            dWdq = -gradSigma_ * f * f;
        }
        return x * (dWdq / (r * h_));
    }

private:
    Real h_ = 1;
    Real invH_ = 1;
    Real sigma_ = 1;
    Real gradSigma_ = 1;
    Real w0_ = 1;
};

}  // namespace swirl
