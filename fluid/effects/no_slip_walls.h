// No-slip walls by ghost particles (Cummins & Rudman 1999), as in the paper's cavity set-up (Section 6):
// the fluid particles within the support radius of a named wall are mirrored across it every step, with
// v_g = 2 v_w − v_i, and the ghosts stand in for that wall's Akinci samples in the viscous Laplacian and
// the micropolar transfer terms (fluid/wall_ghosts.h: what the ghosts carry, the ω mirror, corners).
// The pressure and the density keep the Akinci samples.
#pragma once

#include "fluid/effect.h"
#include "fluid/wall_ghosts.h"

#include <vector>

namespace swirl {

struct NoSlipWallSettings {
    std::vector<MirrorWall> walls;          // planes with their tangential velocities v_w (m/s)
    std::vector<std::uint8_t> replacedSamples;  // per boundary sample: 1 if it lies on one of the walls
};

class NoSlipWalls final : public Effect {
public:
    explicit NoSlipWalls(NoSlipWallSettings s) : s_(std::move(s)) {}
    std::string name() const override { return "no-slip ghosts"; }
    StageHook hooks() const override { return StageHook::AfterNeighborhood; }
    void attach(Simulation& sim) override;
    // Ghost positions and the fluid → ghost neighbor lists for this step's positions.
    void afterNeighborhood(Simulation& sim) override;

    const WallGhosts& ghosts() const { return ghosts_; }

private:
    NoSlipWallSettings s_;
    WallGhosts ghosts_;
};

}  // namespace swirl
