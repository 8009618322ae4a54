#include "app/run/run_limits.h"

#include "coupling/rigid_coupling.h"
#include "app/output/file_util.h"
#include "fluid/effects/emitter.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace swirl {

double sceneSpeedScale(const Simulation& sim, const RigidCoupling* rigid) {
    double speed = 1.0;
    const Vec3d g = sim.gravity();
    const Aabb& dom = sim.settings().domain;
    if (g.norm() > 0) {
        // Height of the domain along g: the largest drop a particle inside it can make.
        const Vec3d down = g.normalized();
        double height = 0;
        for (int d = 0; d < 3; ++d) height += std::abs(down[d]) * (dom.max[d] - dom.min[d]);
        speed = std::max(speed, std::sqrt(2 * g.norm() * height));
    }
    for (const ParticleStore* store : {&sim.fluid(), &sim.boundary()}) {
        const auto& v = store->get<Vec3>("v");
        for (std::size_t i = 0; i < v.size(); ++i) speed = std::max(speed, double(v[i].norm()));
    }
    for (const auto& e : sim.effects())
        if (const auto* em = dynamic_cast<const Emitter*>(e.get())) speed = std::max(speed, em->settings().speed);
    if (rigid)
        for (std::size_t k = 0; k < rigid->states().size(); ++k) {
            const BodyState& b = rigid->states()[k];
            double reach = 0;
            for (const Vec3d& p : rigid->worldMesh(k).vertices) reach = std::max(reach, (p - b.centreOfMass).norm());
            const double omega = b.motion == BodyMotion::Motor ? std::abs(rigid->motorSpeed(k)) : b.angularVelocity.norm();
            speed = std::max(speed, b.linearVelocity.norm() + omega * reach);
        }
    return speed;
}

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
    e.steps = std::max(0.0, endTime - sim.time()) / sim.stableStep(sceneSpeedScale(sim, rigid));
    // Measured on 2 cores: 2–3 µs per particle-step in the shipped 3D scenes of 30k–85k particles (bodies, ~8–25
    // pressure iterations), 0.66–0.8 on the 125k bench, 0.86–1.13 at 1M (docs/scenes.md); 1.5 µs in 2D (fewer
    // neighbors, more iterations). Above 100k the per-step costs that do not grow with the particles (bodies,
    // walls, the step's fixed work) are shared by more of them; scaled by the fourth root of 100k / N, the
    // constant is 1.89 µs at 125k and 1.12 at 1M.
    const double n = double(sim.fluid().size());
    const double usPerParticleStep =
        sim.dimension() == 3 ? 2.0 * std::min(1.0, std::pow(1e5 / std::max(n, 1.0), 0.25)) : 1.5;
    e.wallSeconds = e.steps * n * usPerParticleStep * 1e-6;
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
