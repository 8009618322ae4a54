#include "app/analysis/study.h"

#include "app/exit_codes.h"
#include "app/output/file_util.h"
#include "app/analysis/sampling.h"
#include "app/scene/scene.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <time.h>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

namespace swirl {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The reference scenes. Each knob runs on the ones where its effect shows (see the knob list below).
enum class Bench { DamBreak, Column, Cavity100, Cavity1000 };

struct BenchSpec {
    Bench which;
    const char* id;     // CSV value and file name part
    const char* title;  // for the report
    const char* scene;  // relative to the source directory
    double radius;      // r, m: the study's base resolution
    double endTime;     // s, simulated
    std::vector<std::string> overrides;  // on top of the scene file (besides the radius)
    const char* what;   // what the run is, honestly
};

std::vector<BenchSpec> benches(bool quick) {
    if (quick)
        return {
            {Bench::DamBreak, "dam_break", "2D dam break", "assets/scenes/dam_break_2d.json", 0.008, 0.1, {},
             "quick: 170 particles, first 0.1 s of the surge"},
            {Bench::Column, "column", "2D hydrostatic column", "assets/scenes/hydrostatic_2d.json", 0.02, 0.2, {},
             "quick: 190 particles, 0.2 s (not settled)"},
            {Bench::Cavity100, "cavity_re100", "lid-driven cavity Re = 100", "assets/scenes/cavity_2d.json", 0.01, 0.2,
             {"effects.viscosity.nu=0.01"}, "quick: 2.5k particles, 0.2 s (spin-up only)"},
            {Bench::Cavity1000, "cavity_re1000", "lid-driven cavity Re = 1000", "assets/scenes/cavity_2d.json", 0.01,
             0.2, {"effects.viscosity.nu=0.001"}, "quick: 2.5k particles, 0.2 s (spin-up only)"},
        };
    return {
        {Bench::DamBreak, "dam_break", "2D dam break", "assets/scenes/dam_break_2d.json", 0.002, 0.27, {},
         "Koshizuka & Oka (1996) column L = 0.146 m, 2.7k particles (r = 2 mm), t = 0–0.27 s: the surge until "
         "their last measured front (T = t sqrt(2g/L) = 3.1), before it reaches the far wall"},
        {Bench::Column, "column", "2D hydrostatic column", "assets/scenes/hydrostatic_2d.json", 0.005, 2.0, {},
         "0.6 × 0.5 m column, 3k particles (r = 5 mm), settled for 2 s (XSPH ε = 0.1 of the scene damps the "
         "lattice relaxation; the unit test's setting)"},
        {Bench::Cavity100, "cavity_re100", "lid-driven cavity Re = 100", "assets/scenes/cavity_2d.json", 0.01, 10.0,
         {"effects.viscosity.nu=0.01"},
         "1 m box, 2.5k particles (r = 1 cm), 10 s from rest: close to steady at Re = 100 (the unit test's run; "
         "docs/cavity.md's 26.5 s run at 12k particles is 0.036 in u L2)"},
        {Bench::Cavity1000, "cavity_re1000", "lid-driven cavity Re = 1000", "assets/scenes/cavity_2d.json", 0.01, 10.0,
         {"effects.viscosity.nu=0.001"},
         "same box at ν = 0.001, 10 s from rest: NOT steady (Re = 1000 needs several tens of seconds); the error "
         "measures the spin-up at this resolution, not the steady solution"},
    };
}

// One value of a knob on one bench: a label and the overrides that set it.
struct KnobPoint {
    std::string label;
    std::vector<std::string> overrides;
    double radius = 0;  // > 0: replaces the bench's base radius
};

struct KnobOnBench {
    Bench bench;
    std::vector<KnobPoint> points;
};

struct Knob {
    std::string id, title, key, why;
    std::vector<KnobOnBench> runs;
};

KnobPoint setting(const std::string& label, const std::string& assignment) { return {label, {assignment}, 0}; }

std::vector<KnobPoint> values(const std::string& key, const std::vector<std::string>& vs) {
    std::vector<KnobPoint> out;
    for (const std::string& v : vs) out.push_back(setting(v, key + "=" + v));
    return out;
}

std::vector<KnobPoint> radii(const std::vector<double>& rs) {
    std::vector<KnobPoint> out;
    for (double r : rs) {
        char label[32];
        std::snprintf(label, sizeof label, "%g", r);
        out.push_back({label, {}, r});
    }
    return out;
}

std::vector<Knob> knobs(bool quick) {
    const std::string density = "simulation.pressure.max_density_error_percent";
    const std::string divergence = "simulation.pressure.max_divergence_error_percent";
    const std::string cfl = "simulation.time_step.cfl", xsph = "effects.xsph.epsilon";
    const std::vector<std::string> densityValues = quick ? std::vector<std::string>{"1", "0.01"}
                                                         : std::vector<std::string>{"1", "0.1", "0.01", "0.001"};
    const std::vector<std::string> divergenceValues = quick ? std::vector<std::string>{"1", "0.01"}
                                                            : std::vector<std::string>{"1", "0.1", "0.01"};
    const std::vector<std::string> cflValues = quick ? std::vector<std::string>{"0.5", "1"}
                                                     : std::vector<std::string>{"0.25", "0.5", "0.75", "1"};
    const std::vector<std::string> xsphValues = quick ? std::vector<std::string>{"0", "0.01"}
                                                      : std::vector<std::string>{"0", "0.002", "0.01", "0.05"};
    const std::vector<KnobPoint> micropolar = {{"off", {}, 0}, setting("on", "effects.micropolar.transfer=0.05")};
    std::vector<Knob> k;
    k.push_back({"density_tolerance", "density tolerance η (%)", density,
                 "sets how far the constant-density solve iterates: the dam break (moving, compressed at the impact) "
                 "and the column (pressure) show its effect",
                 {{Bench::DamBreak, values(density, densityValues)}, {Bench::Column, values(density, densityValues)}}});
    k.push_back({"divergence_tolerance", "divergence tolerance η_v (%)", divergence,
                 "the divergence solve keeps Dρ/Dt ≈ 0: visible in the moving dam break and in the resting column",
                 {{Bench::DamBreak, values(divergence, divergenceValues)},
                  {Bench::Column, values(divergence, divergenceValues)}}});
    k.push_back({"particle_radius", "particle radius r (m)", "simulation.particle_radius",
                 "resolution: every measure changes with it; the difference to the finest run is its own column",
                 {{Bench::DamBreak, radii(quick ? std::vector<double>{0.01, 0.008} : std::vector<double>{0.004, 0.003, 0.002, 0.0015})},
                  {Bench::Column, radii(quick ? std::vector<double>{0.025, 0.02} : std::vector<double>{0.01, 0.0075, 0.005})},
                  {Bench::Cavity100, radii(quick ? std::vector<double>{0.01, 0.008} : std::vector<double>{0.01, 0.0071, 0.005})},
                  {Bench::Cavity1000, radii(quick ? std::vector<double>{0.01} : std::vector<double>{0.01, 0.0071})}}});
    k.push_back({"cfl", "CFL factor λ", cfl,
                 "only the dam break moves fast enough for the CFL step to be below Δt_max (the column rests; "
                 "the cavity's lid at 1 m/s gives 0.4 · 2r / 1 m/s > Δt_max = 5 ms at r = 1 cm)",
                 {{Bench::DamBreak, values(cfl, cflValues)}}});
    k.push_back({"micropolar", "micropolar model (ν_t = 0.05 m²/s, the demos' value)", "effects.micropolar.transfer",
                 "adds rotation to the flow: the dam break's front and the Re = 1000 cavity, where CSPH's numerical "
                 "diffusion is largest",
                 {{Bench::DamBreak, micropolar}, {Bench::Cavity1000, micropolar}}});
    k.push_back({"xsph", "XSPH ε", xsph,
                 "XSPH smooths velocities like a viscosity: the dam break's front and the Re = 100 cavity's profile",
                 {{Bench::DamBreak, values(xsph, xsphValues)}, {Bench::Cavity100, values(xsph, xsphValues)}}});
    return k;
}

// ---------------------------------------------------------------------------------------------------------
// Reference data

struct SurgeReference {
    std::vector<double> T, Z;  // T = t sqrt(2g/L), Z = x_front / L (experiment rows only)
};

SurgeReference readSurgeFront(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw SceneError(path + ": cannot read the Koshizuka & Oka surge-front table");
    SurgeReference ref;
    std::string line;
    bool header = false;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        if (!header) {
            header = true;
            continue;
        }
        std::stringstream ss(line);
        std::string kind, t, z;
        std::getline(ss, kind, ',');
        std::getline(ss, t, ',');
        std::getline(ss, z, ',');
        if (kind != "experiment") continue;
        try {
            ref.T.push_back(std::stod(t));
            ref.Z.push_back(std::stod(z));
        } catch (const std::exception&) {
            throw SceneError(path + ": line '" + line + "': expected kind,T,Z with numbers");
        }
    }
    if (ref.T.size() < 2) throw SceneError(path + ": expected at least two 'experiment' rows");
    return ref;
}

// ---------------------------------------------------------------------------------------------------------
// One run

struct RunResult {
    bool ok = true;
    std::string failure;
    std::size_t particles = 0;
    double radius = 0;
    double simSeconds = 0, wallSeconds = 0;
    double cpuSeconds = 0;  // CPU time of all threads in the step: less sensitive than wall time to other jobs
    long steps = 0;
    double pressureIterations = 0, divergenceIterations = 0;  // per step
    long cappedSteps = 0;
    std::map<std::string, double> measures;
    std::vector<double> profile;  // dam break: Z at the reference times; cavity: u on the vertical centre line
};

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

struct StudyContext {
    std::string sourceDir;
    SurgeReference surge;
    ReferenceProfile ghiaU100, ghiaV100, ghiaU1000, ghiaV1000;
    double wallCapSeconds = 600;  // a run that takes longer is stopped and reported
};

RunResult runOne(const StudyContext& ctx, const BenchSpec& bench, const Json& scene, const std::string& path) {
    RunResult out;
    BuiltScene built = buildScene(scene, path);
    Simulation& sim = *built.simulation;
    out.particles = sim.fluid().size();
    out.radius = sim.settings().particleRadius;
    const double r = out.radius;
    const auto& x = sim.fluid().get<Vec3>("x");
    auto maxCoordinate = [&](int axis) {
        return sim.reducer().max(sim.fluid().size(), -1e300, [&](std::size_t i) { return double(x[i][axis]); });
    };
    // The surge front: the rightmost particle that is part of the flow, not spray. Spray is what the
    // divergence solve leaves alone: fewer fluid + boundary neighbours than a free-surface particle has
    // (7 in 2D, 20 in 3D; fluid/settings.h). A single particle thrown ahead would otherwise be "the front".
    const int minNeighbours = sim.dimension() == 2 ? sim.settings().pressure.minNeighborsDivergence2d
                                                   : sim.settings().pressure.minNeighborsDivergence3d;
    auto surgeFront = [&]() {
        const NeighborList& nf = sim.fluidNeighbors();
        const NeighborList& nb = sim.boundaryNeighbors();
        const double front = sim.reducer().max(sim.fluid().size(), -1e300, [&](std::size_t i) {
            return int(nf.count(i) + nb.count(i)) >= minNeighbours ? double(x[i][0]) : -1e300;
        });
        return front > -1e299 ? front : maxCoordinate(0);
    };
    // The lattice fills [0, H] (dam break: [0, L] in x); the outermost centres sit r inside.
    const double L = maxCoordinate(0) + r, H = maxCoordinate(1) + r;
    const double rho0 = sim.restDensity();
    const auto& rho = sim.fluid().get<Real>("density");
    std::vector<double> frontT, frontZ;
    if (bench.which == Bench::DamBreak) {
        frontT.push_back(0);
        frontZ.push_back(1);
    }
    long pIt = 0, dIt = 0, compressedSteps = 0;
    double densitySum = 0, densityMax = 0;
    double wall = 0, cpu = 0;
    const double end = bench.endTime;
    while (sim.time() < end) {
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = processCpuSeconds();
        sim.step(end);
        wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        cpu += processCpuSeconds() - c0;
        ++out.steps;
        const StepReport& rep = sim.lastStep();
        pIt += rep.pressureIterations;
        dIt += rep.divergenceIterations;
        if (rep.pressureCapped) ++out.cappedSteps;
        densitySum += rep.densityErrorPercent;
        // Largest compression of any particle (the densities of this step's search, before the position update).
        const double compression = 100.0 * sim.reducer().max(sim.fluid().size(), 0.0, [&](std::size_t i) {
            return (double(rho[i]) - rho0) / rho0;
        });
        densityMax = std::max(densityMax, compression);
        const double vmax = sim.reducer().max(sim.fluid().size(), 0.0, [&](std::size_t i) {
            return x[i].allFinite() ? 0.0 : 1.0;
        });
        if (vmax > 0 || !std::isfinite(compression)) {
            out.ok = false;
            out.failure = "NaN/Inf at t = " + std::to_string(sim.time()) + " s";
            break;
        }
        // As the run guard (fluid/step_guard.h): one violent step may compress a particle that much, ten in
        // a row only an exploding solve does.
        compressedSteps = compression > 50 ? compressedSteps + 1 : 0;
        if (compressedSteps >= 10) {
            out.ok = false;
            out.failure = "particles compressed by more than 50 % for 10 steps in a row at t = " +
                          std::to_string(sim.time()) + " s";
            break;
        }
        if (wall > ctx.wallCapSeconds) {
            out.ok = false;
            out.failure = "stopped after " + std::to_string(int(wall)) + " s of wall time at t = " +
                          std::to_string(sim.time()) + " s";
            break;
        }
        if (bench.which == Bench::DamBreak) {
            frontT.push_back(sim.time());
            frontZ.push_back((surgeFront() + r) / L);
        }
    }
    out.simSeconds = sim.time();
    out.wallSeconds = wall;
    out.cpuSeconds = cpu;
    out.pressureIterations = out.steps ? double(pIt) / out.steps : 0;
    out.divergenceIterations = out.steps ? double(dIt) / out.steps : 0;
    if (!out.ok) return out;
    out.measures["density_error_avg_percent"] = out.steps ? densitySum / out.steps : kNaN;
    out.measures["density_error_max_percent"] = densityMax;

    switch (bench.which) {
        case Bench::DamBreak: {
            // Z(T) against the measured front, at the measured times the run covers (T = 0 is the start).
            const double scale = std::sqrt(2 * 9.81 / L);
            double sq = 0, worst = 0;
            int n = 0;
            for (std::size_t k = 0; k < ctx.surge.T.size(); ++k) {
                if (ctx.surge.T[k] <= 0) continue;
                const double z = interpolate(frontT, frontZ, ctx.surge.T[k] / scale);
                out.profile.push_back(z);
                if (!std::isfinite(z)) continue;
                const double e = z - ctx.surge.Z[k];
                sq += e * e;
                worst = std::max(worst, std::abs(e));
                ++n;
            }
            out.measures["front_error_rms"] = n ? std::sqrt(sq / n) : kNaN;
            out.measures["front_error_max"] = n ? worst : kNaN;
            break;
        }
        case Bench::Column:
            measureColumn(sim, H, out);  // the last solve's κ with its densities, as the unit test reads them
            break;
        case Bench::Cavity100:
        case Bench::Cavity1000: {
            sim.updateNeighborhoods();
            sim.computeDensities();
            const Json& box = scene["boundaries"][0];
            const Vec3d lo(box["min"][0].get<double>(), box["min"][1].get<double>(), 0);
            const double size = box["max"][0].get<double>() - lo[0];
            const ParticleData data = particleData(sim);
            const bool re100 = bench.which == Bench::Cavity100;
            const ProfileError u = compareCentreline(data, sim.kernel(), re100 ? ctx.ghiaU100 : ctx.ghiaU1000, true, lo,
                                                     size, 1.0);
            const ProfileError v = compareCentreline(data, sim.kernel(), re100 ? ctx.ghiaV100 : ctx.ghiaV1000, false, lo,
                                                     size, 1.0);
            out.measures["ghia_u_l2"] = u.l2;
            out.measures["ghia_u_max"] = u.max;
            out.measures["ghia_v_l2"] = v.l2;
            out.measures["ghia_v_max"] = v.max;
            ReferenceProfile line;
            for (int k = 0; k <= 64; ++k) line.position.push_back(k / 64.0);
            line.value.assign(65, 0.0);
            out.profile = compareCentreline(data, sim.kernel(), line, true, lo, size, 1.0).sampled;
            break;
        }
    }
    return out;
}

// ---------------------------------------------------------------------------------------------------------
// Output

const std::vector<std::string>& measureColumns() {
    static const std::vector<std::string> m = {
        "density_error_avg_percent", "density_error_max_percent", "front_error_rms", "front_error_max",
        "pressure_error_mean",       "pressure_error_worst",      "ghia_u_l2",       "ghia_u_max",
        "ghia_v_l2",                 "ghia_v_max",                "diff_to_finest"};
    return m;
}

std::string number(double v) {
    if (!std::isfinite(v)) return "";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
}

struct Row {
    const Knob* knob;
    const BenchSpec* bench;
    KnobPoint point;
    RunResult result;
    bool reused = false;  // the same resolved scene ran before (same knob value as the scene default)
};

std::string readFirstLine(const std::string& path, const std::string& prefix) {
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line))
        if (line.rfind(prefix, 0) == 0) {
            const auto colon = line.find(':');
            std::string v = colon == std::string::npos ? line : line.substr(colon + 1);
            v.erase(0, v.find_first_not_of(" \t"));
            return v;
        }
    return "unknown";
}

std::string loadAverage() {
    std::ifstream in("/proc/loadavg");
    std::string a, b, c;
    if (!(in >> a >> b >> c)) return "unknown";
    return a + " / " + b + " / " + c;
}

std::string utcNow() {
    const std::time_t t = std::time(nullptr);
    char buf[64];
    std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
    return buf;
}

std::string shellQuote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

// Plots: one per error measure, x = wall seconds per simulated second, one curve per knob that ran on the
// measure's bench, each point labelled with its knob value.
struct PlotSpec {
    Bench bench;
    std::string measure, file, title, ylabel;
};

std::vector<PlotSpec> plotSpecs() {
    return {
        {Bench::DamBreak, "front_error_rms", "dam_break_front_error", "2D dam break: surge front vs Koshizuka & Oka 1996",
         "RMS error of x_front / L"},
        {Bench::DamBreak, "density_error_avg_percent", "dam_break_density_error", "2D dam break: mean density error",
         "achieved mean density error per step, % (average over steps)"},
        {Bench::Column, "pressure_error_mean", "column_pressure_error", "2D column: layer pressure vs rho g d",
         "mean |p - rho g d| / (rho g d) over layers"},
        {Bench::Column, "density_error_avg_percent", "column_density_error", "2D column: mean density error",
         "achieved mean density error per step, %"},
        {Bench::Cavity100, "ghia_u_l2", "cavity_re100_error", "cavity Re = 100: u(x = 0.5) vs Ghia et al. 1982",
         "L2 error of u / U_lid"},
        {Bench::Cavity1000, "ghia_u_l2", "cavity_re1000_error", "cavity Re = 1000 (not steady): u(x = 0.5) vs Ghia et al. 1982",
         "L2 error of u / U_lid"},
    };
}

// A scene with every number as a double, so that "cfl": 1 and "cfl": 1.0 are the same key.
Json numbersAsDoubles(const Json& j) {
    if (j.is_number()) return Json(j.get<double>());
    if (j.is_array() || j.is_object()) {
        Json out = j;
        for (auto it = out.begin(); it != out.end(); ++it) *it = numbersAsDoubles(*it);
        return out;
    }
    return j;
}

bool gnuplotAvailable() { return std::system("gnuplot --version >/dev/null 2>&1") == 0; }

}  // namespace

int runAccuracyStudy(const StudyOptions& opt) {
    std::unique_ptr<tbb::global_control> threadLimit;
    if (opt.threads > 0)
        threadLimit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
    const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
    namespace fs = std::filesystem;
    const auto studyStart = std::chrono::steady_clock::now();
    const std::string loadStart = loadAverage(), dateStart = utcNow();

    StudyContext ctx;
    ctx.sourceDir = opt.sourceDir;
    ctx.wallCapSeconds = opt.quick ? 30 : 300;
    const std::string ref = opt.sourceDir + "/assets/reference/";
    try {
        ctx.surge = readSurgeFront(ref + "koshizuka_oka1996_surge_front.csv");
        ctx.ghiaU100 = readGhiaProfile(ref + "ghia1982_table1_u_vertical_centerline.csv", 100);
        ctx.ghiaV100 = readGhiaProfile(ref + "ghia1982_table2_v_horizontal_centerline.csv", 100);
        ctx.ghiaU1000 = readGhiaProfile(ref + "ghia1982_table1_u_vertical_centerline.csv", 1000);
        ctx.ghiaV1000 = readGhiaProfile(ref + "ghia1982_table2_v_horizontal_centerline.csv", 1000);
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitBadInput;
    }
    try {
        ensureWritableDirectory(opt.outDir);
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitWriteFailed;
    }

    const std::vector<BenchSpec> benchList = benches(opt.quick);
    const std::vector<Knob> knobList = knobs(opt.quick);
    auto benchOf = [&](Bench b) -> const BenchSpec& {
        for (const BenchSpec& s : benchList)
            if (s.which == b) return s;
        return benchList.front();
    };

    // Same resolved scene, same thread count, same binary: same result, so a knob value that equals the
    // scene's default reuses the run (its timing too).
    std::map<std::string, RunResult> cache;
    std::vector<Row> rows;
    std::size_t total = 0, done = 0;
    for (const Knob& k : knobList)
        for (const KnobOnBench& kb : k.runs) total += kb.points.size();
    for (const Knob& k : knobList)
        for (const KnobOnBench& kb : k.runs) {
            const BenchSpec& bench = benchOf(kb.bench);
            for (const KnobPoint& p : kb.points) {
                ++done;
                std::vector<std::string> overrides = bench.overrides;
                char rs[64];
                std::snprintf(rs, sizeof rs, "simulation.particle_radius=%.9g", p.radius > 0 ? p.radius : bench.radius);
                overrides.push_back(rs);
                overrides.insert(overrides.end(), p.overrides.begin(), p.overrides.end());
                const std::string path = opt.sourceDir + "/" + bench.scene;
                Row row{&k, &bench, p, {}, false};
                Json scene;
                try {
                    scene = loadScene(path, overrides);
                } catch (const std::exception& e) {
                    std::cerr << "error: " << e.what() << "\n";
                    return kExitBadInput;
                }
                const std::string key = std::string(bench.id) + "|" + numbersAsDoubles(scene).dump();
                const auto hit = cache.find(key);
                if (hit != cache.end()) {
                    row.result = hit->second;
                    row.reused = true;
                } else {
                    try {
                        row.result = runOne(ctx, bench, scene, path);
                    } catch (const std::exception& e) {
                        std::cerr << "error: " << e.what() << "\n";
                        return kExitBadInput;
                    }
                    cache[key] = row.result;
                }
                const RunResult& r = row.result;
                std::fprintf(stderr, "study [%zu/%zu] %s = %s on %s: %zu particles, %ld steps, %.2f s wall for %.3g s%s%s\n",
                             done, total, k.id.c_str(), p.label.c_str(), bench.id, r.particles, r.steps, r.wallSeconds,
                             r.simSeconds, row.reused ? " (same scene as an earlier run)" : "",
                             r.ok ? "" : (": FAILED, " + r.failure).c_str());
                rows.push_back(std::move(row));
            }
        }

    // Difference to the finest run of the radius sweep, per bench (the last point is the finest).
    for (const Knob& k : knobList) {
        if (k.id != "particle_radius") continue;
        for (const KnobOnBench& kb : k.runs) {
            const Row* finest = nullptr;
            for (const Row& row : rows)
                if (row.knob == &k && row.bench->which == kb.bench && row.result.ok &&
                    (!finest || row.result.radius < finest->result.radius))
                    finest = &row;
            if (!finest || finest->result.profile.empty()) continue;
            for (Row& row : rows) {
                if (row.knob != &k || row.bench->which != kb.bench || !row.result.ok) continue;
                const std::vector<double>& a = row.result.profile;
                const std::vector<double>& b = finest->result.profile;
                if (a.size() != b.size()) continue;
                double sq = 0;
                int n = 0;
                for (std::size_t i = 0; i < a.size(); ++i)
                    if (std::isfinite(a[i]) && std::isfinite(b[i])) {
                        sq += (a[i] - b[i]) * (a[i] - b[i]);
                        ++n;
                    }
                row.result.measures["diff_to_finest"] = n ? std::sqrt(sq / n) : kNaN;
            }
        }
    }

    const double studySeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - studyStart).count();
    const std::string loadEnd = loadAverage();
    const std::string cpu = readFirstLine("/proc/cpuinfo", "model name");
    const unsigned cores = std::thread::hardware_concurrency();

    try {
        // CSV per knob.
        for (const Knob& k : knobList) {
            std::string csv = "scene,value,particle_radius_m,particles,wall_s_per_simulated_s,wall_s,simulated_s,steps,"
                              "pressure_iterations_per_step,divergence_iterations_per_step,pressure_capped_steps,cpu_s_per_simulated_s";
            for (const std::string& m : measureColumns()) csv += "," + m;
            csv += ",status\n";
            for (const Row& row : rows) {
                if (row.knob != &k) continue;
                const RunResult& r = row.result;
                csv += std::string(row.bench->id) + "," + row.point.label + "," + number(r.radius) + "," +
                       std::to_string(r.particles) + "," + number(r.simSeconds > 0 ? r.wallSeconds / r.simSeconds : kNaN) +
                       "," + number(r.wallSeconds) + "," + number(r.simSeconds) + "," + std::to_string(r.steps) + "," +
                       number(r.pressureIterations) + "," + number(r.divergenceIterations) + "," +
                       std::to_string(r.cappedSteps) + "," +
                       number(r.simSeconds > 0 ? r.cpuSeconds / r.simSeconds : kNaN);
                for (const std::string& m : measureColumns()) {
                    const auto it = r.measures.find(m);
                    csv += "," + (it == r.measures.end() ? std::string() : number(it->second));
                }
                csv += "," + std::string(r.ok ? "ok" : "failed: " + r.failure) + "\n";
            }
            writeFileAtomically(opt.outDir + "/" + k.id + ".csv", csv);
        }

        // Markdown report.
        std::ostringstream md;
        md << "# What accuracy costs in time" << (opt.quick ? " (quick run: tiny sizes, not for reading)" : "") << "\n\n";
        md << "Written by `" << (opt.command.empty() ? std::string("swirl study accuracy") : opt.command) << "`.\n\n";
        md << "| | |\n|---|---|\n";
        md << "| date | " << dateStart << " |\n";
        md << "| CPU | " << cpu << " |\n";
        md << "| cores (hardware threads) | " << cores << " |\n";
        md << "| worker threads | " << threads << " |\n";
        md << "| load average (1 / 5 / 15 min) at start | " << loadStart << " |\n";
        md << "| load average at end | " << loadEnd << " |\n";
        char wallText[64];
        std::snprintf(wallText, sizeof wallText, "%.0f s", studySeconds);
        md << "| study wall time | " << wallText << " |\n";
        md << "| compiler | " << "GCC " << __VERSION__ << " |\n\n";
        md << "Wall time per simulated second is the time inside `Simulation::step` only (measures and I/O are "
              "outside it); CPU s / sim s is the process CPU time (all threads) over the same steps, which other "
              "jobs on the machine disturb less than the wall time. The machine may be shared with other jobs (see the load average): timings are upper "
              "bounds with ±20 % noise; compare rows of one table, which ran minutes apart, with that in mind. "
              "A value equal to the scene's default reuses that run (same scene, threads and binary give the same "
              "result).\n\n";
        md << "## Reference scenes\n\n| scene | file | run | measures |\n|---|---|---|---|\n";
        for (const BenchSpec& b : benchList) {
            const char* measures = "";
            switch (b.which) {
                case Bench::DamBreak:
                    measures = "front x/L (front = rightmost particle that is not spray, i.e. has ≥ 7 fluid + boundary "
                               "neighbours, + r) against the experiment of Koshizuka & Oka (1996, "
                               "assets/reference), RMS and max over their measured times";
                    break;
                case Bench::Column:
                    measures = "layer pressure κρ²/ρ0 (layers 4r thick, not the floor's or surface's) against ρ g d: mean "
                               "and worst relative error at the end";
                    break;
                default:
                    measures = "centre-line velocity at the end against Ghia et al. (1982) Tables I/II: L2 and max over "
                               "their points, over the lid speed";
            }
            md << "| " << b.title << " | `" << b.scene << "` | " << b.what << " | " << measures << " |\n";
        }
        md << "\nEvery run also reports the density error: `density avg` is the achieved mean density error of the "
              "constant-density solve averaged over steps (what the tolerance controls), `density max` the largest "
              "compression (ρ − ρ0)/ρ0 of any particle in any step. In the radius sweep, `diff to finest` is the RMS "
              "difference of the front x/L curve (dam break) or of u on the vertical centre line (cavity, 65 "
              "points) to the finest radius of that sweep.\n\n";

        auto measureHeader = [](const std::string& m) -> std::string {
            static const std::map<std::string, std::string> names = {
                {"density_error_avg_percent", "density avg %"}, {"density_error_max_percent", "density max %"},
                {"front_error_rms", "front RMS"},               {"front_error_max", "front max"},
                {"pressure_error_mean", "p error mean"},        {"pressure_error_worst", "p error worst"},
                {"ghia_u_l2", "u L2"},                          {"ghia_u_max", "u max"},
                {"ghia_v_l2", "v L2"},                          {"ghia_v_max", "v max"},
                {"diff_to_finest", "diff to finest"}};
            return names.at(m);
        };
        for (const Knob& k : knobList) {
            md << "## " << k.title << ": `" << k.key << "`\n\n" << k.why << ". Data: `" << k.id << ".csv`.\n\n";
            for (const KnobOnBench& kb : k.runs) {
                const BenchSpec& b = benchOf(kb.bench);
                std::vector<std::string> used;
                for (const std::string& m : measureColumns())
                    for (const Row& row : rows)
                        if (row.knob == &k && row.bench->which == kb.bench && row.result.measures.count(m) &&
                            std::find(used.begin(), used.end(), m) == used.end())
                            used.push_back(m);
                md << "**" << b.title << "**\n\n| value | particles | wall s / sim s | CPU s / sim s | steps | "
                      "p iter / step | div iter / step";
                for (const std::string& m : used) md << " | " << measureHeader(m);
                md << " |\n|---|---|---|---|---|---|---";
                for (std::size_t i = 0; i < used.size(); ++i) md << "|---";
                md << "|\n";
                for (const Row& row : rows) {
                    if (row.knob != &k || row.bench->which != kb.bench) continue;
                    const RunResult& r = row.result;
                    md << "| " << row.point.label << " | " << r.particles << " | "
                       << number(r.simSeconds > 0 ? r.wallSeconds / r.simSeconds : kNaN) << " | "
                       << number(r.simSeconds > 0 ? r.cpuSeconds / r.simSeconds : kNaN) << " | " << r.steps << " | "
                       << number(r.pressureIterations) << (r.cappedSteps ? " (" + std::to_string(r.cappedSteps) + " capped)" : "")
                       << " | " << number(r.divergenceIterations);
                    if (!r.ok) {
                        md << " | failed: " << r.failure;
                        for (std::size_t i = 1; i < used.size(); ++i) md << " | ";
                    } else {
                        for (const std::string& m : used) {
                            const auto it = r.measures.find(m);
                            md << " | " << (it == r.measures.end() ? std::string() : number(it->second));
                        }
                    }
                    md << " |\n";
                }
                md << "\n";
            }
        }

        // Plot data and script.
        fs::create_directories(fs::path(opt.outDir) / "plots");
        std::ostringstream gp;
        gp << "# gnuplot script written by swirl study accuracy; run from this folder: gnuplot accuracy.gp\n"
              "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo noenhanced size 1000,700 font ',10' } "
              "else { set terminal png size 1000,700 }\n"
              "set datafile separator ','\nset grid\nset key below\nset format x '%g'\nset format y '%g'\n"
              "set autoscale fix\nset offsets graph 0.08, graph 0.08, graph 0.08, graph 0.08\n"
              "set xlabel 'wall seconds per simulated second (2D, this machine)'\n";
        std::vector<std::string> pngs;
        for (const PlotSpec& ps : plotSpecs()) {
            std::ostringstream dat;
            std::vector<std::string> titles;
            bool positive = true;
            double xLo = 1e300, xHi = 0, yLo = 1e300, yHi = 0;
            for (const Knob& k : knobList) {
                bool any = false;
                for (const Row& row : rows) {
                    if (row.knob != &k || row.bench->which != ps.bench || !row.result.ok) continue;
                    const auto it = row.result.measures.find(ps.measure);
                    if (it == row.result.measures.end() || !std::isfinite(it->second) || row.result.simSeconds <= 0) continue;
                    if (!any) dat << "# " << k.id << "\n";
                    any = true;
                    if (it->second <= 0) positive = false;
                    const double cost = row.result.wallSeconds / row.result.simSeconds;
                    xLo = std::min(xLo, cost);
                    xHi = std::max(xHi, cost);
                    yLo = std::min(yLo, it->second);
                    yHi = std::max(yHi, it->second);
                    dat << number(row.result.wallSeconds / row.result.simSeconds) << "," << number(it->second) << ",\""
                        << row.point.label << "\"\n";
                }
                if (any) {
                    dat << "\n\n";
                    titles.push_back(k.title);
                }
            }
            if (titles.empty()) continue;
            const std::string datName = "plots/" + ps.file + ".csv";
            writeFileAtomically(opt.outDir + "/" + datName, dat.str());
            gp << "\nset output '" << ps.file << ".png.tmp'\nset title \"" << ps.title << "\"\nset ylabel \"" << ps.ylabel
               << "\"\n"
               // Logarithmic where the values span more than a factor 20 (below that a log axis shows no tick labels).
               << (xHi > 20 * xLo ? "set logscale x\n" : "unset logscale x\n")
               << (positive && yHi > 20 * yLo ? "set logscale y\n" : "unset logscale y\n") << "plot ";
            for (std::size_t i = 0; i < titles.size(); ++i) {
                std::string t = titles[i];
                for (char& c : t)
                    if (c == '"') c = '\'';
                gp << (i ? ", \\\n     " : "") << "'" << datName << "' index " << i << " using 1:2 with linespoints lt " << i + 1 << " lw 2 pt 7 title \""
                   << t << "\", '' index " << i << " using 1:2:3 with labels offset char 0.8,0.6 font ',8' textcolor lt " << i + 1 << " notitle";
            }
            gp << "\nunset output\n";
            pngs.push_back(ps.file);
        }
        writeFileAtomically(opt.outDir + "/accuracy.gp", gp.str());

        std::string plotNote;
        if (!opt.plot) {
            plotNote = "Plots were not drawn (disabled); `gnuplot accuracy.gp` in this folder draws them.";
        } else if (!gnuplotAvailable()) {
            plotNote = "gnuplot is not installed, so no PNG plots were drawn; `gnuplot accuracy.gp` in this folder "
                       "draws them from `plots/*.csv` (Debian: `apt-get install gnuplot-nox`).";
            std::cerr << "study: gnuplot not found: wrote " << opt.outDir << "/accuracy.gp and plots/*.csv, no PNGs\n";
        } else {
            const std::string cmd = "cd " + shellQuote(opt.outDir) + " && gnuplot accuracy.gp";
            const int rc = std::system(cmd.c_str());
            int drawn = 0;
            for (const std::string& p : pngs) {
                const fs::path tmp = fs::path(opt.outDir) / (p + ".png.tmp"), png = fs::path(opt.outDir) / (p + ".png");
                std::error_code ec;
                if (fs::exists(tmp, ec) && fs::file_size(tmp, ec) > 0) {
                    fs::rename(tmp, png, ec);
                    if (!ec) ++drawn;
                } else {
                    fs::remove(tmp, ec);
                }
            }
            if (rc != 0 || drawn != int(pngs.size())) {
                plotNote = "gnuplot failed (exit " + std::to_string(rc) + "); " + std::to_string(drawn) + " of " +
                           std::to_string(pngs.size()) + " plots drawn.";
                std::cerr << "study: " << plotNote << "\n";
            } else {
                plotNote = "Plots (gnuplot, `accuracy.gp` from `plots/*.csv`): error against wall time per simulated "
                           "second, one curve per knob, points labelled with the knob's value.";
            }
        }
        md << "## Plots\n\n" << plotNote << "\n\n";
        for (const std::string& p : pngs)
            if (fs::exists(fs::path(opt.outDir) / (p + ".png"))) md << "![" << p << "](" << p << ".png)\n\n";
        writeFileAtomically(opt.outDir + "/README.md", md.str());
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitWriteFailed;
    }
    std::fprintf(stderr, "study: %zu runs (%zu distinct) in %.0f s; wrote %s/README.md, one CSV per knob and the plots\n",
                 rows.size(), cache.size(), studySeconds, opt.outDir.c_str());
    return kExitSuccess;
}

}  // namespace swirl
