// Open flows: an inflow emitter and an outflow sink (the river scene).
//
// Emitter: a rectangle (a segment in 2D) with centre c, unit flow direction n and half extents along two
// in-plane axes, through which water enters at speed U. Each step the last emitted layer has moved
// U Δt further; whenever it is 2r downstream of the rectangle, a new layer of particles on the 2r lattice
// is placed behind it (at the distance the flow has covered past 2r), so the inflow keeps the rest
// spacing and the volume rate U · area exactly, whatever the time step. Particles in the first 2r past
// the rectangle are held at U (an inflow piston), so the water ahead cannot push new layers back. A layer that would land within
// r of existing fluid (the water ahead piled up, or a splash) waits for the next step instead.
//
// Sink: particles whose centre enters an axis-aligned box are removed (and counted) after the step.
// Both keep the particle store's capacity reserved up front (at most the particles the emitter can add
// by end_time, when that is known), so a step does not reallocate.
#pragma once

#include "fluid/effect.h"
#include "fluid/types.h"

#include <vector>

namespace swirl {

struct EmitterSettings {
    Vec3d centre{0, 0, 0};       // m
    Vec3d direction{1, 0, 0};    // flow direction n (normalised)
    Vec3d halfExtents{0.1, 0.1, 0};  // half sizes along the two in-plane axes a, b (2D: a only), m
    double speed = 1.0;          // U, m/s
    double startTime = 0, endTime = 1e300;  // s
};

class Emitter final : public Effect {
public:
    Emitter(EmitterSettings s, double reserveUntil) : s_(s), reserveUntil_(reserveUntil) {}
    std::string name() const override { return "emitter"; }
    StageHook hooks() const override { return StageHook::BeforeNeighborhood; }
    void attach(Simulation& sim) override;
    void beforeNeighborhood(Simulation& sim) override;
    std::size_t layerSize() const { return layer_.size(); }
    const EmitterSettings& settings() const { return s_; }
    std::vector<double> saveState() const override { return {travelled_}; }
    void restoreState(const std::vector<double>& state) override;

private:
    bool blocked(const Simulation& sim, const Vec3d& offset) const;
    EmitterSettings s_;
    double reserveUntil_;
    std::vector<Vec3d> layer_;     // lattice offsets in the rectangle's plane
    Vec3d axisA_{0, 1, 0}, axisB_{0, 0, 1};  // the rectangle's in-plane axes
    double travelled_ = 0;         // distance the last layer has moved since it was emitted, m
    double spacing_ = 0;
    std::vector<Vec3> x_, v_;      // reused buffers of one layer
};

class Sink final : public Effect {
public:
    explicit Sink(Aabb region) : region_(region) {}
    std::string name() const override { return "sink"; }
    StageHook hooks() const override { return StageHook::BeforeNeighborhood; }
    void beforeNeighborhood(Simulation& sim) override;

private:
    Aabb region_;
    std::vector<std::uint8_t> remove_;
};

}  // namespace swirl
