// Basic numeric types shared by every layer.
//
// Particle fields are stored in single precision (Real = float): the DFSPH loops are bound by memory
// traffic, and float halves it. Positions in a 10 m domain keep ~1 µm resolution, far below any particle
// radius we support. Reductions that feed reported quantities (errors, energies, momenta) accumulate in
// double. Configure with -DSWIRL_DOUBLE=ON to run everything in double precision.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cstddef>
#include <cstdint>

namespace swirl {

#ifdef SWIRL_DOUBLE
using Real = double;
#else
using Real = float;
#endif

using Vec3 = Eigen::Matrix<Real, 3, 1>;
using Vec3d = Eigen::Vector3d;
using Index = std::uint32_t;

// Axis-aligned box in metres.
struct Aabb {
    Vec3d min{0, 0, 0};
    Vec3d max{0, 0, 0};

    bool contains(const Vec3d& p) const {
        return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
    }
    void extend(const Aabb& o) {
        min = min.cwiseMin(o.min);
        max = max.cwiseMax(o.max);
    }
    Aabb expanded(double margin) const {
        return {min - Vec3d::Constant(margin), max + Vec3d::Constant(margin)};
    }
};

}  // namespace swirl
