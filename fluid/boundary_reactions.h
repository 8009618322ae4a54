// Forces that the fluid exerts on the boundary particles of rigid bodies, summed per body.
//
// Every fluid–boundary interaction is a pair force: whatever a term adds to fluid particle i because of
// boundary particle b (pressure, viscosity, XSPH, micropolar transfer), the body that owns b receives the
// exact opposite. The terms are evaluated in fluid-particle loops, so instead of scattering into boundary
// particles (a race), each fluid chunk of parallel.h owns one accumulator per body; chunks are summed in
// chunk order, so the total is deterministic whatever the thread schedule. Torque is accumulated as the
// moment about the origin, Σ x_b × F_b; the coupling layer moves it to the body's centre of mass
// (τ_c = Σ x_b × F_b − c × Σ F_b), so this layer needs no body geometry.
//
// The sink exists only when a scene has rigid bodies (Simulation::enableBoundaryReactions); effects ask
// `sim.boundaryReactions()` and skip the bookkeeping when it is null.
#pragma once

#include "fluid/parallel.h"
#include "fluid/types.h"

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace swirl {

// How a body's velocity responds to an impulse: Δv = m⁻¹ J, ΔΩ = I⁻¹ (r × J) about `centre`. Zero for
// static and kinematic bodies. The pressure solve uses it to treat the bodies implicitly (see dfsph.h).
struct BodyResponse {
    Vec3d centre{0, 0, 0};                                        // m
    double inverseMass = 0;                                       // 1/kg
    Eigen::Matrix3d inverseInertia = Eigen::Matrix3d::Zero();     // 1/(kg m²), world frame
    bool responds() const { return inverseMass > 0 || !inverseInertia.isZero(); }
};

class BoundaryReactions {
public:
    static constexpr std::int32_t kNoBody = -1;  // a static wall: its reaction is absorbed

    // `bodyOf[b]`: the body boundary particle b belongs to, or kNoBody.
    void configure(std::vector<std::int32_t> bodyOf, int bodyCount) {
        bodyOf_ = std::move(bodyOf);
        bodies_ = bodyCount;
    }
    int bodyCount() const { return bodies_; }

    // Body responses for the implicit pressure coupling, set by the coupling layer each step.
    void setResponses(const std::vector<BodyResponse>& r) {
        responses_ = r;
        responsive_ = false;
        for (const BodyResponse& b : r) responsive_ |= b.responds();
    }
    bool anyResponsive() const { return responsive_; }
    const std::vector<BodyResponse>& responses() const { return responses_; }
    std::int32_t bodyOf(Index b) const { return bodyOf_[b]; }
    const std::vector<std::int32_t>& bodies() const { return bodyOf_; }

    // Zeroes the accumulators for a pass over `fluidCount` particles (allocates only when the count grows).
    void reset(std::size_t fluidCount) {
        const std::size_t need = chunkCount(fluidCount) * std::size_t(bodies_);
        if (force_.size() < need) force_.resize(need), moment_.resize(need);
        std::fill(force_.begin(), force_.begin() + need, Vec3d::Zero());
        std::fill(moment_.begin(), moment_.begin() + need, Vec3d::Zero());
        chunks_ = chunkCount(fluidCount);
    }

    // Fluid particle i (inside a parallel.h chunk loop) pushes boundary particle b at xb with `force` (N).
    void add(std::size_t i, Index b, const Vec3& xb, const Vec3d& force) {
        const std::int32_t body = bodyOf_[b];
        if (body == kNoBody) return;
        const std::size_t k = (i / kChunk) * std::size_t(bodies_) + std::size_t(body);
        force_[k] += force;
        moment_[k] += xb.cast<double>().cross(force);
    }

    // A couple on `body` (N m; no force), such as the micropolar spin exchange's torque. Added once per step
    // outside the chunk loops, so it goes to the first chunk's accumulator.
    void addTorque(std::int32_t body, const Vec3d& torque) {
        if (body == kNoBody || chunks_ == 0) return;
        moment_[std::size_t(body)] += torque;
    }

    // Adds `scale` times another sink's accumulators (same bodies, reset for the same fluid count), chunk by
    // chunk, so the total stays deterministic.
    void addScaled(const BoundaryReactions& other, double scale) {
        const std::size_t count = std::min(chunks_, other.chunks_) * std::size_t(bodies_);
        for (std::size_t k = 0; k < count; ++k) {
            force_[k] += scale * other.force_[k];
            moment_[k] += scale * other.moment_[k];
        }
    }

    // Totals per body since the last reset, added to `force` (N) and `moment` (N m about the origin).
    void accumulate(std::vector<Vec3d>& force, std::vector<Vec3d>& moment) const {
        for (std::size_t c = 0; c < chunks_; ++c)
            for (int body = 0; body < bodies_; ++body) {
                force[body] += force_[c * bodies_ + body];
                moment[body] += moment_[c * bodies_ + body];
            }
    }

    std::size_t memoryBytes() const {
        return bodyOf_.capacity() * sizeof(std::int32_t) + (force_.capacity() + moment_.capacity()) * sizeof(Vec3d);
    }

private:
    std::vector<std::int32_t> bodyOf_;
    int bodies_ = 0;
    std::size_t chunks_ = 0;
    std::vector<Vec3d> force_, moment_;  // [chunk][body]
    std::vector<BodyResponse> responses_;
    bool responsive_ = false;
};

}  // namespace swirl
