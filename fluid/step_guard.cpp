#include "fluid/step_guard.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <unordered_set>

namespace swirl {

StepGuard::StepGuard(StepGuardSettings settings) : settings_(settings) {}

const char* guardKindName(GuardKind kind) {
    switch (kind) {
        case GuardKind::None: return "none";
        case GuardKind::NonFinite: return "NaN/Inf";
        case GuardKind::LeftDomain: return "fluid left the closed domain";
        case GuardKind::DensityBlowUp: return "density blow-up";
        case GuardKind::SpeedBlowUp: return "speed blow-up";
        case GuardKind::TimeStepCollapse: return "time step collapsed to its minimum";
    }
    return "?";
}

namespace {
std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
    char buf[256];
    std::snprintf(buf, sizeof buf, f, a, b, c, d);
    return buf;
}
}  // namespace

GuardViolation StepGuard::check(const Simulation& sim) {
    const std::size_t n = sim.fluid().size();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    const Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Real* rho = sim.fluid().get<Real>("density").data();
    const Aabb dom = sim.settings().domain;
    const double rho0 = sim.settings().restDensity;
    const double compressionLimit = rho0 * (1 + settings_.maxCompressionPercent / 100);

    // One pass: the first non-finite particle, the particles outside, the most compressed and the fastest.
    std::vector<std::size_t> nonFinite, outside, compressed;
    std::size_t densest = 0, fastest = 0, fastestConnected = 0;
    double maxRho = -1, maxSpeed2 = -1, maxConnectedSpeed2 = -1;
    // A particle with no neighbor at all is spray in ballistic flight: it exerts no force, so however fast it
    // was thrown it cannot feed an instability, and the speed guard leaves it out (the CFL step still follows
    // it). Measured: single particles squeezed out of a lid's corner or from under a sinking box at 9–36 m/s
    // stopped two shipped scenes whose fluid stayed well inside the limit.
    const NeighborList& fnl = sim.fluidNeighbors();
    const NeighborList& bnl = sim.boundaryNeighbors();
    const bool listsCurrent = fnl.particleCount() == n && bnl.particleCount() == n;
    for (std::size_t i = 0; i < n; ++i) {
        if (!x[i].allFinite() || !v[i].allFinite()) {
            if (nonFinite.size() < settings_.maxOffenders) nonFinite.push_back(i);
            continue;
        }
        if (!dom.contains(x[i].cast<double>())) {
            if (outside.empty()) firstLeaver_ = i;
            outside.push_back(i);
        }
        if (double(rho[i]) > maxRho) maxRho = rho[i], densest = i;
        if (double(rho[i]) > compressionLimit && compressed.size() < settings_.maxOffenders) compressed.push_back(i);
        const double s2 = v[i].cast<double>().squaredNorm();
        if (s2 > maxSpeed2) maxSpeed2 = s2, fastest = i;
        if (s2 > maxConnectedSpeed2 && (!listsCurrent || fnl.count(i) + bnl.count(i) > 0))
            maxConnectedSpeed2 = s2, fastestConnected = i;
    }

    GuardViolation g;
    g.step = sim.stepCount();
    g.time = sim.time();
    auto name = [&](GuardKind kind, std::size_t i, std::string quantity, std::vector<std::size_t> offenders) {
        g.kind = kind;
        g.particle = i;
        g.position = x[i].cast<double>();
        g.velocity = v[i].cast<double>();
        g.quantity = std::move(quantity);
        if (offenders.size() > settings_.maxOffenders) offenders.resize(settings_.maxOffenders);
        g.offenders = std::move(offenders);
        return g;
    };

    if (!nonFinite.empty()) {
        const std::size_t i = nonFinite.front();
        return name(GuardKind::NonFinite, i,
                    std::string(x[i].allFinite() ? "velocity" : "position") + " is not finite (" +
                        std::to_string(nonFinite.size()) + (nonFinite.size() >= settings_.maxOffenders ? "+" : "") +
                        " particles)",
                    nonFinite);
    }

    const bool hadOutside = outsideMax_ > 0;
    outsideNow_ = outside.size();
    outsideMax_ = std::max(outsideMax_, outsideNow_);
    firstLeft_ = !hadOutside && outsideNow_ > 0;
    if (settings_.closedDomain && double(outside.size()) > settings_.maxLeakFraction * double(n)) {
        const std::size_t i = outside.front();
        return name(GuardKind::LeftDomain, i,
                    std::to_string(outside.size()) + " of " + std::to_string(n) +
                        " fluid particles are outside the domain [" +
                        fmt("%g, %g, %g", dom.min[0], dom.min[1], dom.min[2]) + "] – [" +
                        fmt("%g, %g, %g", dom.max[0], dom.max[1], dom.max[2]) + "] m (limit " +
                        fmt("%g %%", 100 * settings_.maxLeakFraction) + " of the fluid)",
                    outside);
    }

    if (n > 0) {
        const double compressionPercent = 100 * (maxRho - rho0) / rho0;
        maxCompressionSeen_ = std::max(maxCompressionSeen_, compressionPercent);
        compressedSteps_ = compressionPercent > settings_.maxCompressionPercent ? compressedSteps_ + 1 : 0;
        if (compressedSteps_ >= settings_.compressionSteps) {
            // The most compressed first.
            std::vector<std::size_t> offenders{densest};
            for (std::size_t i : compressed)
                if (i != densest) offenders.push_back(i);
            return name(GuardKind::DensityBlowUp, densest,
                        fmt("density error (ρ − ρ0)/ρ0 = %.1f %% (ρ = %.6g kg/m³), above %g %% for %g steps in a row",
                            compressionPercent, maxRho, settings_.maxCompressionPercent, compressedSteps_) +
                            " (" + std::to_string(compressed.size()) + " particles above)",
                        offenders);
        }

        const auto& ts = sim.settings().timeStep;
        const double speed = std::sqrt(maxSpeed2);
        const double cflStep = speed > 0 ? ts.cflFactor * 0.4 * sim.settings().spacing() / speed : 1e300;
        pinnedSteps_ = (ts.minStep < ts.maxStep && cflStep < ts.minStep) ? pinnedSteps_ + 1 : 0;
        if (pinnedSteps_ >= settings_.minStepSteps)
            return name(GuardKind::TimeStepCollapse, fastest,
                        fmt("speed |v| = %.4g m/s asks for a CFL step of %.3g s, below the minimum %.3g s, for %g steps "
                            "in a row",
                            speed, cflStep, ts.minStep, pinnedSteps_),
                        {fastest});

        const double connectedSpeed = std::sqrt(std::max(0.0, maxConnectedSpeed2));
        fastSteps_ = settings_.maxSpeed > 0 && connectedSpeed > settings_.maxSpeed ? fastSteps_ + 1 : 0;
        if (fastSteps_ >= settings_.speedSteps) {
            std::vector<std::size_t> offenders{fastestConnected};
            const double limit2 = settings_.maxSpeed * settings_.maxSpeed;
            for (std::size_t i = 0; i < n && offenders.size() < settings_.maxOffenders; ++i)
                if (i != fastestConnected && double(v[i].cast<double>().squaredNorm()) > limit2) offenders.push_back(i);
            return name(GuardKind::SpeedBlowUp, fastestConnected,
                        fmt("speed |v| = %.4g m/s, above the limit of %.4g m/s for %g "
                            "steps in a row",
                            connectedSpeed, settings_.maxSpeed, fastSteps_) +
                            " (" + std::to_string(offenders.size()) + " particles above)",
                        offenders);
        }
    }
    return g;
}

std::vector<std::size_t> withNeighbors(const Simulation& sim, const std::vector<std::size_t>& offenders) {
    std::vector<std::size_t> out;
    std::unordered_set<std::size_t> seen;
    for (std::size_t i : offenders)
        if (seen.insert(i).second) out.push_back(i);
    const NeighborList& nl = sim.fluidNeighbors();
    for (std::size_t i : offenders) {
        if (i >= nl.particleCount()) continue;
        for (const Index* j = nl.begin(i); j != nl.end(i); ++j)
            if (std::size_t(*j) < sim.fluid().size() && seen.insert(std::size_t(*j)).second) out.push_back(std::size_t(*j));
    }
    return out;
}

std::vector<double> StepGuard::saveState() const {
    return {double(compressedSteps_), double(pinnedSteps_), double(outsideNow_), double(outsideMax_),
            double(firstLeaver_), firstLeft_ ? 1.0 : 0.0, maxCompressionSeen_};
}

void StepGuard::restoreState(const std::vector<double>& s) {
    if (s.size() != 7) throw std::invalid_argument("step guard: saved state has " + std::to_string(s.size()) + " values, expected 7");
    compressedSteps_ = int(s[0]);
    pinnedSteps_ = int(s[1]);
    outsideNow_ = std::size_t(s[2]);
    outsideMax_ = std::size_t(s[3]);
    firstLeaver_ = std::size_t(s[4]);
    firstLeft_ = s[5] != 0;
    maxCompressionSeen_ = s[6];
}

}  // namespace swirl
