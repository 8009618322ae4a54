// Ghost particles for no-slip walls (Cummins & Rudman 1999; the paper's Section 6 cavity set-up).
//
// Each fluid particle i closer than the support radius h to a planar wall is mirrored across it; the
// ghost carries v_g = 2 v_w − v_i, so that the SPH interpolation of v between a particle and its ghost is
// v_w on the wall (the velocity field is odd about the wall, relative to v_w). A particle near two walls
// of different axes (a corner, or three in a 3D corner) is also mirrored across both (all), so that the
// corner region outside the fluid is filled too.
//
// Design note: what the ghosts carry.
// - Ghosts are neighbors in the viscous Laplacian ν Δv and in the micropolar transfer terms (∇×v, ∇×ω)
//   only, with the mass m and density ρ_i of their source. They do not enter the density or the pressure
//   solve: the Akinci wall samples keep doing that (they are calibrated for the rest density at the wall,
//   fluid/boundary.h), and the ghosts replace those samples in the viscous terms of the walls they mirror
//   (WallGhosts::replacesSample), so that the wall friction is not counted twice.
// - Velocity of a ghost mirrored across walls w_1 … w_k (k distinct axes). One mirror: 2 v_w − v. Two
//   mirrors applied one after the other give v + 2(v_w2 − v_w1), which depends on the order where the
//   walls move differently (the lid's corners, where the wall velocity itself jumps); the mean of all
//   orders is used: k = 2: v_g = v; k = 3: v_g = (2/3)(v_w1 + v_w2 + v_w3) − v.
// - Microrotation of a ghost. At a no-slip wall with normal n the tangential velocity is odd about the
//   wall (relative to v_w) and the normal velocity vanishes on it, so the vorticity there is dominated by
//   the wall-normal shear n × ∂v/∂n, which the mirror keeps (∂v_t/∂n is even across the wall), while the
//   normal component of the vorticity (tangential derivatives of v_t) changes sign. ω, which relaxes to
//   ½ ∇×v (eq. 7), is mirrored the same way: the tangential components are kept, the normal one flips,
//   ω_g = (I − 2 n nᵀ) ω_i per mirror. In 2D (ω along z, every wall normal in the plane) this is
//   ω_g = ω_i: the wall is not a no-spin wall, the shear layer's spin continues across it. The rule is
//   first order in the distance to the wall; composed for corner ghosts.
//
// A particle past any of the wall planes (between a wall and its Akinci samples, or escaped through a
// corner) gets no ghost.
//
// The buffers only grow: once the ghost count has reached its peak a step does not allocate.
#pragma once

#include "fluid/kernel.h"
#include "fluid/neighborhood.h"
#include "fluid/types.h"

#include <array>
#include <cstdint>
#include <vector>

namespace swirl {

// One planar wall: the plane x[axis] = position, fluid on the side where side · (x[axis] − position) > 0.
struct MirrorWall {
    int axis = 0;             // 0, 1, 2: the wall normal is ±e_axis
    double position = 0;      // m
    int side = 1;             // +1: fluid at larger coordinates (a min face), −1: a max face
    Vec3d velocity{0, 0, 0};  // v_w, m/s, tangential (the normal component must be 0)
};

class WallGhosts {
public:
    static constexpr int kMaxWalls = 6;

    // Walls (at most 6, at most two per axis); `replaced` flags the boundary samples whose viscous role
    // the ghosts take (one flag per boundary sample, or empty).
    void configure(std::vector<MirrorWall> walls, std::vector<std::uint8_t> replaced, const GridSpec& spec);

    // Ghost positions for the fluid positions x (n of them) and the fluid → ghost neighbor lists (with
    // kernel-gradient factors), in parallel, deterministic.
    void rebuild(const Vec3* x, std::size_t n, const CubicSplineKernel& kernel);

    std::size_t size() const { return count_; }
    const Vec3* positions() const { return x_.data(); }
    const Index* sources() const { return source_.data(); }
    const NeighborList& neighbors() const { return neighbors_; }
    const std::vector<MirrorWall>& walls() const { return walls_; }
    bool replacesSample(Index b) const { return !replaced_.empty() && replaced_[b] != 0; }
    bool replacesAnySample() const { return !replaced_.empty(); }

    // v_g from the source's velocity.
    Vec3 velocity(Index g, const Vec3& vSource) const {
        const Image& im = images_[image_[g]];
        return im.velocitySign * vSource + im.velocityOffset;
    }
    // ω_g from the source's ω (or any field mirrored like ω, e.g. ω/ρ²).
    Vec3 microrotation(Index g, const Vec3& wSource) const { return images_[image_[g]].omegaSign.cwiseProduct(wSource); }

    std::size_t memoryBytes() const;

private:
    struct Image {  // one combination of mirrors (a bit set over walls_)
        Real velocitySign = 1;
        Vec3 velocityOffset = Vec3::Zero();
        Vec3 omegaSign = Vec3::Ones();
        Real positionSign[3] = {1, 1, 1};
        Vec3 positionOffset = Vec3::Zero();  // x_g = positionSign ⊙ x + positionOffset
        bool valid = false;                  // at most one wall per axis
    };
    std::vector<MirrorWall> walls_;
    std::array<Image, 1 << kMaxWalls> images_{};
    std::vector<std::uint8_t> replaced_;
    GridSpec spec_;
    Real h_ = 0;

    std::size_t count_ = 0;
    std::vector<std::uint8_t> nearMask_;   // per fluid particle: walls within h
    std::vector<Index> chunkOffset_;       // per chunk of fluid particles: first ghost
    std::vector<Vec3> x_;
    std::vector<Index> source_;
    std::vector<std::uint8_t> image_;
    CellGrid grid_;
    NeighborList neighbors_;
};

}  // namespace swirl
