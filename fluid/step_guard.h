// Cheap sanity checks of a running simulation, made after every step: NaN/Inf, fluid leaving the domain,
// density blow-up, and a time step pinned at its minimum. A run that has gone wrong is stopped at the step
// where it went wrong (with the particles to look at) instead of hours later with nothing to show.
// One serial pass over x, v and ρ per step (~3 ms per million particles, well under 1 % of a step).
#pragma once

#include "fluid/simulation.h"

#include <string>
#include <vector>

namespace swirl {

struct StepGuardSettings {
    // Closed domain (the fluid starts inside closed tanks, or the scene gives simulation.domain): a particle
    // beyond the domain, which lies 4r past the walls, has leaked through a wall. Open domain (a tank without
    // a lid, free fluid): leaving is outflow by design, counted and reported but not an error.
    bool closedDomain = true;
    // Closed domain: stop when more than this share of the fluid is outside. 0.1 %: a wall that lets a
    // few particles through in a splash is worth a look but not a lost run; one that leaks a visible
    // amount is broken. In scenes of fewer than 1000 particles a single leaked particle stops the run.
    double maxLeakFraction = 0.001;
    // Per-particle compression (ρ − ρ0)/ρ0 of the last neighbor search. A converged DFSPH step keeps the
    // mean below 0.01 %; the worst single particle reached 9–24 % on the shipped dam breaks, floating bodies
    // and propeller and 21 % under a 10 ρ0 disc landing in the stress suite. 50 % means neighbors at ~80 %
    // of the lattice spacing, which only an exploding solve produces (78 % in the r = 5 mm pool explosion). Must persist for this many steps in a row,
    // so one violent impact step is not mistaken for a blow-up.
    double maxCompressionPercent = 50.0;
    int compressionSteps = 10;
    // Steps in a row in which the CFL step (λ · 0.4 · 2r / max|v|) is below Δt_min, i.e. the fastest particle
    // crosses more than the CFL distance per step and the time step cannot follow it. Not applied when
    // Δt_min = Δt_max (a fixed step the user chose).
    int minStepSteps = 50;
    // Speed blow-up: the fastest fluid particle above maxSpeed (m/s) for speedSteps steps in a row. 0: off.
    // The app sets it from the speeds the scene can produce (app/run/run_limits.h): an instability (an unstable
    // ν_t/Θ, a solver that diverged) drives particles far beyond them long before anything is NaN.
    double maxSpeed = 0;
    int speedSteps = 10;
    // Most offending particles listed in a violation (the diagnostic file adds their neighbors).
    std::size_t maxOffenders = 1000;
};

enum class GuardKind { None, NonFinite, LeftDomain, DensityBlowUp, TimeStepCollapse, SpeedBlowUp };

struct GuardViolation {
    GuardKind kind = GuardKind::None;
    long step = 0;
    double time = 0;                     // s
    std::size_t particle = 0;            // fluid particle index (store order at this step)
    Vec3d position{0, 0, 0};             // m
    Vec3d velocity{0, 0, 0};             // m/s
    std::string quantity;                // what was out of bounds, with its value and limit
    std::vector<std::size_t> offenders;  // up to maxOffenders fluid particle indices, `particle` first
    // With a distribution (fluid/distribution.h) every process finds the same violation at the same step, and
    // this process holds the particle named (the fastest, the densest, a non-finite or leaving one) or not.
    bool heldHere = true;
    explicit operator bool() const { return kind != GuardKind::None; }
};

class StepGuard {
public:
    explicit StepGuard(StepGuardSettings settings = {});

    // Checks the state after a step; returns a violation (kind None when all is well).
    GuardViolation check(const Simulation& sim);

    // Open domain bookkeeping: particles outside the domain after the last check, the most at any check,
    // and whether this check saw the first ones leave (for a one-time note).
    std::size_t outsideNow() const { return outsideNow_; }
    std::size_t outsideMax() const { return outsideMax_; }
    bool firstLeftThisStep() const { return firstLeft_; }
    std::size_t firstLeaver() const { return firstLeaver_; }
    double maxCompressionPercent() const { return maxCompressionSeen_; }  // over all checks

    const StepGuardSettings& settings() const { return settings_; }

    // The counters of the checks so far (steps in a row compressed or pinned, the maxima), for checkpoints.
    std::vector<double> saveState() const;
    void restoreState(const std::vector<double>& state);  // throws std::invalid_argument on a wrong size

private:
    struct Scan;
    Scan scan(const Simulation& sim) const;
    GuardViolation violation(const Simulation& sim, GuardKind kind, std::size_t particle, std::string quantity,
                             std::vector<std::size_t> offenders) const;
    GuardViolation quiet(const Simulation& sim) const;
    GuardViolation nonFiniteViolation(const Simulation& sim, const Scan& s) const;
    GuardViolation checkLeak(const Simulation& sim, const Scan& s);
    GuardViolation checkCompression(const Simulation& sim, const Scan& s);
    GuardViolation checkTimeStep(const Simulation& sim, const Scan& s);
    GuardViolation checkSpeed(const Simulation& sim, const Scan& s);

    StepGuardSettings settings_;
    int compressedSteps_ = 0, pinnedSteps_ = 0, fastSteps_ = 0;
    std::size_t outsideNow_ = 0, outsideMax_ = 0, firstLeaver_ = 0;
    bool firstLeft_ = false;
    double maxCompressionSeen_ = 0;
};

// The offending particles followed by their fluid neighbors of the last neighbor search (each once).
std::vector<std::size_t> withNeighbors(const Simulation& sim, const std::vector<std::size_t>& offenders);

// "NaN/Inf", "left the domain", ... for messages.
const char* guardKindName(GuardKind kind);

}  // namespace swirl
