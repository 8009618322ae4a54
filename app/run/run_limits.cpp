#include "app/run/run_limits.h"

#include "app/output/file_util.h"
#include "fluid/effects/emitter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace swirl {

double longestStableStep(const Simulation& sim) {
    const double g = sim.gravity().norm();
    return g > 0 ? 0.2 * std::sqrt(sim.settings().particleRadius / g) : 1e300;
}

StepGuardSettings runGuardSettings(const BuiltScene& scene) {
    StepGuardSettings s;
    s.closedDomain = scene.closedDomain;
    s.maxSpeed = blowUpSpeed(sceneSpeedScale(*scene.simulation, scene.rigid));
    return s;
}

std::string formatDuration(double s) {
    char buf[32];
    if (!std::isfinite(s) || s < 0) return "?";
    if (s < 60)
        std::snprintf(buf, sizeof buf, "%.0fs", s);
    else if (s < 3600)
        std::snprintf(buf, sizeof buf, "%dm%02ds", int(s / 60), int(s) % 60);
    else
        std::snprintf(buf, sizeof buf, "%dh%02dm", int(s / 3600), int(s / 60) % 60);
    return buf;
}

// The CFL steps to endTime at a speed that starts at the scene's initial speed and grows at 2 g up to its speed
// scale: in the first 0.1–0.2 s of the shipped 3D scenes the fastest particle gains speed at 2–5 g (its CFL
// speed: 3.2 m/s at 0.15 s in the dragons and the river, 3.7 m/s at 0.075 s in the dam break), and a run of a
// few steps is over before the fluid has fallen far. Midpoint rule over 64 pieces of the run.
static double estimateSteps(const Simulation& sim, const RigidCoupling* rigid, double endTime) {
    const double duration = std::max(0.0, endTime - sim.time());
    const double v0 = sceneInitialSpeed(sim, rigid), vmax = std::max(v0, freeFallSpeed(sim));
    const double rise = 2 * sim.gravity().norm();  // m/s²
    constexpr int kPieces = 64;
    double steps = 0;
    for (int k = 0; k < kPieces; ++k) {
        const double t = (k + 0.5) * duration / kPieces;
        steps += duration / kPieces / sim.stableStep(std::min(vmax, v0 + rise * t));
    }
    return steps;
}

RunEstimate estimateRun(const Simulation& sim, const RigidCoupling* rigid, double endTime) {
    RunEstimate e;
    // Particles the emitters can still add (a sink may remove as many: an upper bound).
    double emitted = 0;
    const double spacing = 2 * sim.settings().particleRadius;
    for (const auto& effect : sim.effects())
        if (const auto* em = dynamic_cast<const Emitter*>(effect.get())) {
            const EmitterSettings& es = em->settings();
            const double duration = std::min(endTime, es.endTime) - std::max(sim.time(), es.startTime);
            emitted += std::max(0.0, duration) * es.speed / spacing * double(em->layerSize());
        }
    e.residentBytes = double(residentMemoryBytes());
    e.memoryBytes = e.residentBytes + double(sim.pendingMemoryBytes(sim.fluid().size() + std::size_t(emitted)));
    e.steps = estimateSteps(sim, rigid, endTime);
    // Measured on 2 cores, 2026-12-24, outputs off (docs/scenes.md): 0.9–1.1 µs per particle-step in the shipped
    // 3D scenes of 11k–84k particles, 0.66–0.8 on the 118k bench, 0.86–1.10 at 1M, 0.79 at 12M; 0.5–1.1 in the
    // 2D scenes of 1k–7k. Per step, about 1 ms that does not grow with the particles (the 3.4k-particle pool's
    // steps take 9 ms at 26 pressure iterations).
    const double n = double(sim.fluid().size());
    const double usPerParticleStep = sim.dimension() == 3 ? 1.0 : 0.6;
    e.wallSeconds = e.steps * (1e-3 + n * usPerParticleStep * 1e-6);
    return e;
}

void printRunEstimate(const Simulation& sim, const RunEstimate& e) {
    const auto& ts = sim.settings().timeStep;
    if (ts.maxStep > longestStableStep(sim))
        std::fprintf(stderr,
                     "swirl: warning: simulation.time_step.max = %g s is long for r = %g m under gravity: fluid columns "
                     "gained energy or exploded above about 0.2 sqrt(r/g) = %.2g s in our measurements (docs/status.md, Known limits); "
                     "consider --set simulation.time_step.max=%.2g\n",
                     ts.maxStep, sim.settings().particleRadius, longestStableStep(sim), longestStableStep(sim));
    if (sim.diffusionStepLimit() < ts.minStep)
        std::fprintf(stderr,
                     "swirl: warning: the viscosity needs time steps of at most %.3g s (simulation.time_step.viscous "
                     "(2r)^2 / nu) but simulation.time_step.min = %g s: steps at the minimum may be unstable; lower "
                     "the viscosity, raise the particle radius or lower simulation.time_step.min\n",
                     sim.diffusionStepLimit(), ts.minStep);
    std::fprintf(stderr, "swirl: estimate: %.0f MB, ~%.0f steps, ~%s on 2 cores (the progress line's ETA refines it)\n",
                 e.memoryBytes / 1e6, e.steps, formatDuration(e.wallSeconds).c_str());
}

}  // namespace swirl
