// Uniform gravity: a_i += g. Named "gravity" in a scene; without it the fluid is weightless (the
// lid-driven cavity has no gravity).
#pragma once

#include "fluid/effect.h"
#include "fluid/types.h"

namespace swirl {

class Gravity final : public Effect {
public:
    explicit Gravity(const Vec3d& g) : g_(g) {}  // g, m/s²
    std::string name() const override { return "gravity"; }
    StageHook hooks() const override { return StageHook::Accelerations; }
    void attach(Simulation& sim) override;
    void addAccelerations(Simulation& sim) override;

private:
    Vec3d g_;
};

}  // namespace swirl
