// Settings of the fluid layer, with the symbol and unit of every field. The app fills these from the
// scene (app/scene/scene_schema.cpp holds the user-facing names, defaults and ranges).
#pragma once

#include "fluid/types.h"

namespace swirl {

struct TimeStepSettings {
    double cflFactor = 1.0;  // λ, 1: Δt = λ · 0.4 · 2r / max|v|
    double minStep = 1e-5;   // Δt_min, s
    double maxStep = 5e-3;   // Δt_max, s
    // C_ν, 1: explicit diffusion (ν Δv, ζ Δω/Θ) keeps Δt ≤ C_ν (2r)²/D, D the largest diffusivity an effect
    // applies. The SPH Laplacian on a lattice is stable up to 0.38 in 2D and 0.34 in 3D (its largest
    // eigenvalue); a Stokes channel was measured stable at 0.3, overshooting at 0.38, exploding at 0.45.
    double viscousFactor = 0.25;
};

enum class PressureIteration { Jacobi, ConjugateGradient, BoundedConjugateGradient };

// DFSPH (Bender & Koschier 2017). Errors are averages over the fluid particles, relative to ρ0.
struct PressureSolverSettings {
    PressureIteration iteration = PressureIteration::ConjugateGradient;  // see fluid/dfsph.h
    double maxDensityErrorPercent = 0.01;    // η, %: mean (ρ* − ρ0)/ρ0 after the constant-density solve
    double maxDivergenceErrorPercent = 0.1;  // η_v, %: mean Δt · (Dρ/Dt)/ρ0 after the divergence solve
    int minIterations = 2;                   // constant-density solve
    int maxIterations = 100;
    bool divergenceSolve = true;
    int minDivergenceIterations = 1;
    int maxDivergenceIterations = 100;
    double warmStartFactor = 0.5;  // share of last step's stiffness the density solve applies first (0 disables), 1
    // The same share for the divergence solve, 1. From zero (0) the 118k bench's run is 5 % shorter (fewer
    // density iterations too), but the forces at rest are less accurate: a submerged box's buoyancy +2.7 %
    // instead of +0.6 % (docs/performance.md, "Accuracy knobs that buy time").
    double divergenceWarmStartFactor = 0.5;
    // The same share for the bounded CG's density solve (its divergence solve starts from zero), 1. Higher than
    // CG's: what the surface no longer needs is projected away instead of pulling (fluid/dfsph_bounded_cg.cpp).
    double boundedWarmStartFactor = 0.7;
    bool stopOnCompressionOnly = false;  // CG: stop on the mean compression instead of the mean |error|
    bool implicitBodies = true;          // CG: dynamic rigid bodies respond to the pressure within the solve
    // U_c, m/s: the constant-density solve removes the compression the particles already have (ρ_i/ρ0 − 1, not
    // the one their velocities are about to add, which it always removes) no faster than moving them apart at
    // U_c would: at most d U_c Δt / 2r of it in one step, the rest in the next steps. 0: no limit.
    // Why: a particle caught in the film under a landing body can be 20–50 % compressed. Removing that in one
    // step pushes it and its neighbours out at ~c 2r / Δt; that speed shortens the CFL step, and the shorter step
    // asks for a faster push (measured: 18 → 97 → 202 m/s and the fluid's energy ×15 in two steps). Limited, the
    // push stays below ~U_c whatever Δt. Scenes set it to a share of their speed scale
    // (simulation.pressure.correction_speed_share, docs/status.md "Known limits").
    double compressionCorrectionSpeed = 0;
    // Particles with fewer neighbors (fluid + boundary) are free-surface spray: the divergence solve
    // leaves them alone, as in the reference implementation (20 in 3D, 7 in 2D).
    int minNeighborsDivergence3d = 20;
    int minNeighborsDivergence2d = 7;
};

struct FluidSettings {
    int dimension = 3;              // 2 or 3
    double particleRadius = 0.025;  // r, m; lattice spacing 2r, support radius h = 4r
    double restDensity = 1000.0;    // ρ0, kg/m³
    TimeStepSettings timeStep;
    PressureSolverSettings pressure;
    int sortEvery = 32;  // steps between Morton re-sorts of the particle store
    Aabb domain;         // m; particles outside are counted (and clamped into the search grid)

    double supportRadius() const { return 4.0 * particleRadius; }
    double spacing() const { return 2.0 * particleRadius; }
};

}  // namespace swirl
