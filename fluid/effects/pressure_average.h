// The pressure a probe reads, averaged over time: each particle's pressure stiffness
//   k_i = κ_i + (Δt_div / Δt) κ^v_i   (m²/s², the two solves' pressure of the step; p_i = ρ_i² k_i / ρ0)
// summed as an impulse Σ k_i Δt over the steps since the last sample, so that a sample reads the mean
//   k̄_i = Σ k_i Δt / Σ Δt
// over its window, as a transducer integrating over its response time would.
//
// Why not the last step's k_i: a step's κ is the pressure that removes that step's density error, and the error
// the solves' tolerance leaves (0.01 % of ρ0) enters it divided by Δt². On a short step (one that lands on a frame
// or sample time) that share dominates: a 0.5 ms landing step of a 3D dam break read 665 Pa at a point where the
// samples around it read 4,300–4,800 Pa (5,473 Pa as a window's mean). The impulse k Δt is what moves the fluid,
// and the kick one step gives the next step's divergence solve takes back, so over a window of several steps the
// kicks cancel; a window that holds a short step and not the next still reads high or low (docs/outputs.md).
//
// Only in scenes with pressure point probes (app/output/probes.h); the field is persistent, so a checkpoint
// resumes the window bit for bit. Particles emitted during a window count from their first step.
#pragma once

#include "fluid/effect.h"
#include "fluid/types.h"

namespace swirl {

class PressureAverage final : public Effect {
public:
    static constexpr const char* kField = "probes.stiffness_impulse";  // Σ k_i Δt, m²/s
    std::string name() const override { return "pressure average"; }
    StageHook hooks() const override { return StageHook::AfterPressure; }
    void attach(Simulation& sim) override;
    void afterPressure(Simulation& sim) override;
    std::vector<double> saveState() const override { return {window_}; }
    void restoreState(const std::vector<double>& state) override;

    // s: the window summed so far (0 right after restart).
    double window() const { return window_; }
    // Starts the next window (after a sample).
    void restart(Simulation& sim);

private:
    double window_ = 0;
};

}  // namespace swirl
