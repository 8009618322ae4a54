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

// One pass over the fluid: the first non-finite particles, the particles outside, the most compressed and the
// fastest. A particle with no neighbor at all is spray in ballistic flight: it exerts no force, so however fast
// it was thrown it cannot feed an instability, and the speed guard leaves it out (the CFL step still follows
// it). Measured: single particles squeezed out of a lid's corner or from under a sinking box at 9–36 m/s
// stopped two shipped scenes whose fluid stayed well inside the limit.
// With a distribution the counts and maxima are over all processes (the decisions are the same everywhere);
// the particle lists and indices are this process's own, and `holds…` say whether it has the extreme one.
struct StepGuard::Scan {
    std::vector<std::size_t> nonFinite, outside, compressed;
    std::size_t densest = 0, fastest = 0, fastestConnected = 0;
    double maxRho = -1, maxSpeed2 = -1, maxConnectedSpeed2 = -1;
    double count = 0, nonFiniteCount = 0, outsideCount = 0;
    bool holdsDensest = true, holdsFastest = true, holdsFastestConnected = true;
};

StepGuard::Scan StepGuard::scan(const Simulation& sim) const {
    const std::size_t n = sim.ownedCount();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    const Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Real* rho = sim.fluid().get<Real>("density").data();
    const Aabb dom = sim.settings().domain;
    const double compressionLimit = sim.settings().restDensity * (1 + settings_.maxCompressionPercent / 100);
    const NeighborList& fnl = sim.fluidNeighbors();
    const NeighborList& bnl = sim.boundaryNeighbors();
    const bool listsCurrent = fnl.particleCount() == n && bnl.particleCount() == n;
    Scan s;
    for (std::size_t i = 0; i < n; ++i) {
        if (!x[i].allFinite() || !v[i].allFinite()) {
            if (s.nonFinite.size() < settings_.maxOffenders) s.nonFinite.push_back(i);
            s.nonFiniteCount += 1;
            continue;
        }
        if (!dom.contains(x[i].cast<double>())) s.outside.push_back(i);
        if (double(rho[i]) > s.maxRho) s.maxRho = rho[i], s.densest = i;
        if (double(rho[i]) > compressionLimit && s.compressed.size() < settings_.maxOffenders) s.compressed.push_back(i);
        const double s2 = v[i].cast<double>().squaredNorm();
        if (s2 > s.maxSpeed2) s.maxSpeed2 = s2, s.fastest = i;
        if (s2 > s.maxConnectedSpeed2 && (!listsCurrent || fnl.count(i) + bnl.count(i) > 0))
            s.maxConnectedSpeed2 = s2, s.fastestConnected = i;
    }
    s.count = double(n);
    s.outsideCount = double(s.outside.size());
    if (sim.distribution()) {
        double sums[3] = {s.count, s.nonFiniteCount, s.outsideCount};
        sim.sumOverProcesses(sums, 3);
        s.count = sums[0], s.nonFiniteCount = sums[1], s.outsideCount = sums[2];
        const double rho = sim.maxOverProcesses(s.maxRho), v2 = sim.maxOverProcesses(s.maxSpeed2);
        const double c2 = sim.maxOverProcesses(s.maxConnectedSpeed2);
        s.holdsDensest = n > 0 && s.maxRho == rho;
        s.holdsFastest = n > 0 && s.maxSpeed2 == v2;
        s.holdsFastestConnected = n > 0 && s.maxConnectedSpeed2 == c2;
        s.maxRho = rho, s.maxSpeed2 = v2, s.maxConnectedSpeed2 = c2;
    }
    return s;
}

// A violation of `kind` at particle i of the step just checked.
GuardViolation StepGuard::violation(const Simulation& sim, GuardKind kind, std::size_t i, std::string quantity,
                                    std::vector<std::size_t> offenders) const {
    GuardViolation g;
    g.step = sim.stepCount();
    g.time = sim.time();
    g.kind = kind;
    g.particle = i;
    if (i < sim.ownedCount()) {  // a process of a distributed run may own no particle
        g.position = sim.fluid().get<Vec3>("x")[i].cast<double>();
        g.velocity = sim.fluid().get<Vec3>("v")[i].cast<double>();
    }
    g.quantity = std::move(quantity);
    if (offenders.size() > settings_.maxOffenders) offenders.resize(settings_.maxOffenders);
    g.offenders = std::move(offenders);
    return g;
}

GuardViolation StepGuard::check(const Simulation& sim) {
    const Scan s = scan(sim);
    const auto held = [](GuardViolation g, bool here) {
        g.heldHere = here;
        return g;
    };
    if (s.nonFiniteCount > 0) return held(nonFiniteViolation(sim, s), !s.nonFinite.empty());
    if (GuardViolation g = checkLeak(sim, s)) return held(g, !s.outside.empty());
    if (s.count == 0) return quiet(sim);
    if (GuardViolation g = checkCompression(sim, s)) return held(g, s.holdsDensest);
    if (GuardViolation g = checkTimeStep(sim, s)) return held(g, s.holdsFastest);
    if (GuardViolation g = checkSpeed(sim, s)) return held(g, s.holdsFastestConnected);
    return quiet(sim);
}

GuardViolation StepGuard::quiet(const Simulation& sim) const {
    GuardViolation g;
    g.step = sim.stepCount();
    g.time = sim.time();
    return g;
}

GuardViolation StepGuard::nonFiniteViolation(const Simulation& sim, const Scan& s) const {
    const std::size_t i = s.nonFinite.empty() ? 0 : s.nonFinite.front();  // none here: another process has them
    const bool position = !s.nonFinite.empty() && !sim.fluid().get<Vec3>("x")[i].allFinite();
    // Alone, the count of the listed ones ("10+" when the list is full); distributed, every process's count.
    const std::size_t shown = sim.distribution() ? std::size_t(s.nonFiniteCount) : s.nonFinite.size();
    const bool capped = !sim.distribution() && s.nonFinite.size() >= settings_.maxOffenders;
    return violation(sim, GuardKind::NonFinite, i,
                     std::string(position ? "position" : "velocity") + " is not finite (" + std::to_string(shown) +
                         (capped ? "+" : "") + " particles)",
                     s.nonFinite);
}

// Open domain: outflow is counted (and the first leaver noted); closed domain: more than maxLeakFraction out is a leak.
GuardViolation StepGuard::checkLeak(const Simulation& sim, const Scan& s) {
    const std::size_t n = std::size_t(s.count);
    const Aabb dom = sim.settings().domain;
    if (!s.outside.empty()) firstLeaver_ = s.outside.front();
    const bool hadOutside = outsideMax_ > 0;
    outsideNow_ = std::size_t(s.outsideCount);
    outsideMax_ = std::max(outsideMax_, outsideNow_);
    firstLeft_ = !hadOutside && outsideNow_ > 0;
    if (!settings_.closedDomain || !(s.outsideCount > settings_.maxLeakFraction * double(n))) return quiet(sim);
    return violation(sim, GuardKind::LeftDomain, s.outside.empty() ? 0 : s.outside.front(),
                     std::to_string(std::size_t(s.outsideCount)) + " of " + std::to_string(n) +
                         " fluid particles are outside the domain [" + fmt("%g, %g, %g", dom.min[0], dom.min[1], dom.min[2]) +
                         "] – [" + fmt("%g, %g, %g", dom.max[0], dom.max[1], dom.max[2]) + "] m (limit " +
                         fmt("%g %%", 100 * settings_.maxLeakFraction) + " of the fluid)",
                     s.outside);
}

GuardViolation StepGuard::checkCompression(const Simulation& sim, const Scan& s) {
    const double rho0 = sim.settings().restDensity;
    const double compressionPercent = 100 * (s.maxRho - rho0) / rho0;
    maxCompressionSeen_ = std::max(maxCompressionSeen_, compressionPercent);
    compressedSteps_ = compressionPercent > settings_.maxCompressionPercent ? compressedSteps_ + 1 : 0;
    if (compressedSteps_ < settings_.compressionSteps) return quiet(sim);
    std::vector<std::size_t> offenders{s.densest};  // the most compressed first
    for (std::size_t i : s.compressed)
        if (i != s.densest) offenders.push_back(i);
    return violation(sim, GuardKind::DensityBlowUp, s.densest,
                     fmt("density error (ρ − ρ0)/ρ0 = %.1f %% (ρ = %.6g kg/m³), above %g %% for %g steps in a row",
                         compressionPercent, s.maxRho, settings_.maxCompressionPercent, compressedSteps_) +
                         " (" + std::to_string(s.compressed.size()) + " particles above)",
                     offenders);
}

GuardViolation StepGuard::checkTimeStep(const Simulation& sim, const Scan& s) {
    const auto& ts = sim.settings().timeStep;
    const double speed = std::sqrt(s.maxSpeed2);
    const double cflStep = speed > 0 ? ts.cflFactor * 0.4 * sim.settings().spacing() / speed : 1e300;
    pinnedSteps_ = (ts.minStep < ts.maxStep && cflStep < ts.minStep) ? pinnedSteps_ + 1 : 0;
    if (pinnedSteps_ < settings_.minStepSteps) return quiet(sim);
    return violation(sim, GuardKind::TimeStepCollapse, s.fastest,
                     fmt("speed |v| = %.4g m/s asks for a CFL step of %.3g s, below the minimum %.3g s, for %g steps "
                         "in a row",
                         speed, cflStep, ts.minStep, pinnedSteps_),
                     {s.fastest});
}

GuardViolation StepGuard::checkSpeed(const Simulation& sim, const Scan& s) {
    const double connectedSpeed = std::sqrt(std::max(0.0, s.maxConnectedSpeed2));
    fastSteps_ = settings_.maxSpeed > 0 && connectedSpeed > settings_.maxSpeed ? fastSteps_ + 1 : 0;
    if (fastSteps_ < settings_.speedSteps) return quiet(sim);
    const std::size_t n = sim.ownedCount();
    const Vec3* v = sim.fluid().get<Vec3>("v").data();
    std::vector<std::size_t> offenders{s.fastestConnected};
    const double limit2 = settings_.maxSpeed * settings_.maxSpeed;
    for (std::size_t i = 0; i < n && offenders.size() < settings_.maxOffenders; ++i)
        if (i != s.fastestConnected && double(v[i].cast<double>().squaredNorm()) > limit2) offenders.push_back(i);
    return violation(sim, GuardKind::SpeedBlowUp, s.fastestConnected,
                     fmt("speed |v| = %.4g m/s, above the limit of %.4g m/s for %g steps in a row", connectedSpeed,
                         settings_.maxSpeed, fastSteps_) +
                         " (" + std::to_string(offenders.size()) + " particles above)",
                     offenders);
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
