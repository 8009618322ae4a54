#include "app/analysis/study_internal.h"

#include "app/run/run_limits.h"
#include "fluid/step_guard.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <time.h>

namespace swirl::accuracy_study {

namespace {

double processCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Interpolates a time series (t ascending) at time `t`, NaN outside.
double interpolate(const std::vector<double>& ts, const std::vector<double>& ys, double t) {
    if (ts.empty() || t < ts.front() || t > ts.back()) return kNaN;
    const auto it = std::lower_bound(ts.begin(), ts.end(), t);
    const std::size_t k = std::size_t(it - ts.begin());
    if (k == 0) return ys[0];
    const double a = (t - ts[k - 1]) / std::max(1e-300, ts[k] - ts[k - 1]);
    return ys[k - 1] + a * (ys[k] - ys[k - 1]);
}

// Layer pressures of a resting column against ρ g d, as tests/unit/hydrostatic_test.cpp measures them:
// p = κ ρ²/ρ0 averaged over layers 4r thick, leaving out the layer at the floor and the one at the surface.
void measureColumn(Simulation& sim, double H, RunResult& out) {
    const double r0 = sim.settings().particleRadius, layer = 4 * r0, g = 9.81, rho0 = sim.restDensity();
    const auto& x = sim.fluid().get<Vec3>("x");
    const auto& rho = sim.fluid().get<Real>("density");
    const auto& kappa = sim.fluid().get<Real>("dfsph.kappa");
    const int layers = int(H / layer);
    std::vector<double> pSum(std::max(layers, 0), 0), dSum(std::max(layers, 0), 0);
    std::vector<int> count(std::max(layers, 0), 0);
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
        const int k = int(x[i][1] / layer);
        if (k < 0 || k >= layers) continue;
        pSum[k] += double(kappa[i]) * rho[i] * rho[i] / rho0;
        dSum[k] += H - x[i][1];
        ++count[k];
    }
    double worst = 0, sum = 0;
    int used = 0;
    for (int k = 1; k < layers - 1; ++k) {
        if (count[k] < 5) continue;
        const double p = pSum[k] / count[k], expected = rho0 * g * dSum[k] / count[k];
        const double e = std::abs(p - expected) / expected;
        worst = std::max(worst, e);
        sum += e;
        ++used;
    }
    out.measures["pressure_error_mean"] = used ? sum / used : kNaN;
    out.measures["pressure_error_worst"] = used ? worst : kNaN;
}

double maxCoordinate(Simulation& sim, int axis) {
    const auto& x = sim.fluid().get<Vec3>("x");
    return sim.reducer().max(sim.fluid().size(), -1e300, [&](std::size_t i) { return double(x[i][axis]); });
}

// The surge front: the rightmost particle that is part of the flow, not spray. Spray is what the divergence
// solve leaves alone: fewer fluid + boundary neighbors than a free-surface particle has (7 in 2D, 20 in 3D;
// fluid/settings.h). A single particle thrown ahead would otherwise be "the front".
double surgeFront(Simulation& sim) {
    const int minNeighbors = sim.dimension() == 2 ? sim.settings().pressure.minNeighborsDivergence2d
                                                   : sim.settings().pressure.minNeighborsDivergence3d;
    const auto& x = sim.fluid().get<Vec3>("x");
    const NeighborList& nf = sim.fluidNeighbors();
    const NeighborList& nb = sim.boundaryNeighbors();
    const double front = sim.reducer().max(sim.fluid().size(), -1e300, [&](std::size_t i) {
        return int(nf.count(i) + nb.count(i)) >= minNeighbors ? double(x[i][0]) : -1e300;
    });
    return front > -1e299 ? front : maxCoordinate(sim, 0);
}

// What is summed while the run steps.
struct StepTotals {
    long pressureIterations = 0, divergenceIterations = 0;
    double densityErrorSum = 0;  // %
    double wall = 0, cpu = 0;    // s, inside Simulation::step only
    std::vector<double> frontT, frontZ;  // dam break: the surge front x/L over time
};

// Steps to the bench's end time under the run-time guards and the wall cap; false, with out.failure, when
// one of them stopped the run.
bool advance(const StudyContext& ctx, const BenchSpec& bench, Simulation& sim, StepGuard& guard, double L,
             StepTotals& sum, RunResult& out) {
    const double r = sim.settings().particleRadius;
    while (sim.time() < bench.endTime) {
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = processCpuSeconds();
        sim.step(bench.endTime);
        sum.wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        sum.cpu += processCpuSeconds() - c0;
        ++out.steps;
        const StepReport& rep = sim.lastStep();
        sum.pressureIterations += rep.pressureIterations;
        sum.divergenceIterations += rep.divergenceIterations;
        if (rep.pressureCapped) ++out.cappedSteps;
        sum.densityErrorSum += rep.densityErrorPercent;
        if (const GuardViolation v = guard.check(sim)) {
            out.failure = std::string(guardKindName(v.kind)) + " at t = " + std::to_string(sim.time()) + " s (" +
                          v.quantity + ")";
            return false;
        }
        if (sum.wall > ctx.wallCapSeconds) {
            out.failure = "stopped after " + std::to_string(int(sum.wall)) + " s of wall time at t = " +
                          std::to_string(sim.time()) + " s";
            return false;
        }
        if (bench.which == Bench::DamBreak) {
            sum.frontT.push_back(sim.time());
            sum.frontZ.push_back((surgeFront(sim) + r) / L);
        }
    }
    return true;
}

// Z(T) against the measured front, at the measured times the run covers (T = 0 is the start).
void measureSurge(const StudyContext& ctx, const StepTotals& sum, double L, RunResult& out) {
    const double scale = std::sqrt(2 * 9.81 / L);
    double sq = 0, worst = 0;
    int n = 0;
    for (std::size_t k = 0; k < ctx.surge.T.size(); ++k) {
        if (ctx.surge.T[k] <= 0) continue;
        const double z = interpolate(sum.frontT, sum.frontZ, ctx.surge.T[k] / scale);
        out.profile.push_back(z);
        if (!std::isfinite(z)) continue;
        const double e = z - ctx.surge.Z[k];
        sq += e * e;
        worst = std::max(worst, std::abs(e));
        ++n;
    }
    out.measures["front_error_rms"] = n ? std::sqrt(sq / n) : kNaN;
    out.measures["front_error_max"] = n ? worst : kNaN;
}

// Centre-line velocities at the end against Ghia et al. (1982), and u on the vertical centre line at 65 points
// (the radius sweep's difference to its finest run).
void measureCavity(const StudyContext& ctx, bool re100, const Json& scene, Simulation& sim, RunResult& out) {
    sim.updateNeighborhoods();
    sim.computeDensities();
    const Json& box = scene["boundaries"][0];
    const Vec3d lo(box["min"][0].get<double>(), box["min"][1].get<double>(), 0);
    const double size = box["max"][0].get<double>() - lo[0];
    const ParticleData data = particleData(sim);
    const ProfileError u = compareCentreline(data, sim.kernel(), re100 ? ctx.ghiaU100 : ctx.ghiaU1000, true, lo, size, 1.0);
    const ProfileError v = compareCentreline(data, sim.kernel(), re100 ? ctx.ghiaV100 : ctx.ghiaV1000, false, lo, size, 1.0);
    out.measures["ghia_u_l2"] = u.l2;
    out.measures["ghia_u_max"] = u.max;
    out.measures["ghia_v_l2"] = v.l2;
    out.measures["ghia_v_max"] = v.max;
    ReferenceProfile line;
    for (int k = 0; k <= 64; ++k) line.position.push_back(k / 64.0);
    line.value.assign(65, 0.0);
    out.profile = compareCentreline(data, sim.kernel(), line, true, lo, size, 1.0).sampled;
}

}  // namespace

RunResult runOne(const StudyContext& ctx, const BenchSpec& bench, const Json& scene, const std::string& path) {
    RunResult out;
    BuiltScene built = buildScene(scene, path);
    Simulation& sim = *built.simulation;
    out.particles = sim.fluid().size();
    out.radius = sim.settings().particleRadius;
    // The lattice fills [0, H] (dam break: [0, L] in x); the outermost centres sit r inside.
    const double L = maxCoordinate(sim, 0) + out.radius, H = maxCoordinate(sim, 1) + out.radius;
    StepGuard guard(runGuardSettings(built));
    StepTotals sum;
    if (bench.which == Bench::DamBreak) {
        sum.frontT.push_back(0);
        sum.frontZ.push_back(1);
    }
    out.ok = advance(ctx, bench, sim, guard, L, sum, out);
    out.simSeconds = sim.time();
    out.wallSeconds = sum.wall;
    out.cpuSeconds = sum.cpu;
    out.pressureIterations = out.steps ? double(sum.pressureIterations) / out.steps : 0;
    out.divergenceIterations = out.steps ? double(sum.divergenceIterations) / out.steps : 0;
    if (!out.ok) return out;
    out.measures["density_error_avg_percent"] = out.steps ? sum.densityErrorSum / out.steps : kNaN;
    // Largest compression (ρ − ρ0)/ρ0 of any particle in any step (the densities of each step's search).
    out.measures["density_error_max_percent"] = guard.maxCompressionPercent();
    switch (bench.which) {
        case Bench::DamBreak: measureSurge(ctx, sum, L, out); break;
        case Bench::Column: measureColumn(sim, H, out); break;  // the last solve's κ with its densities
        case Bench::Cavity100:
        case Bench::Cavity1000: measureCavity(ctx, bench.which == Bench::Cavity100, scene, sim, out); break;
    }
    return out;
}

}  // namespace swirl::accuracy_study
