#include "app/analysis/study.h"

#include "app/analysis/study_internal.h"
#include "app/exit_codes.h"
#include "app/output/file_util.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

namespace swirl {

namespace accuracy_study {
namespace {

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

// A scene the study cannot load: the run stops with kExitBadInput.
struct StudyInputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

StudyContext readReferences(const StudyOptions& opt) {
    StudyContext ctx;
    ctx.sourceDir = opt.sourceDir;
    ctx.wallCapSeconds = opt.quick ? 30 : 300;
    const std::string ref = opt.sourceDir + "/assets/reference/";
    ctx.surge = readSurgeFront(ref + "koshizuka_oka1996_surge_front.csv");
    ctx.ghiaU100 = readGhiaProfile(ref + "ghia1982_table1_u_vertical_centerline.csv", 100);
    ctx.ghiaV100 = readGhiaProfile(ref + "ghia1982_table2_v_horizontal_centerline.csv", 100);
    ctx.ghiaU1000 = readGhiaProfile(ref + "ghia1982_table1_u_vertical_centerline.csv", 1000);
    ctx.ghiaV1000 = readGhiaProfile(ref + "ghia1982_table2_v_horizontal_centerline.csv", 1000);
    return ctx;
}

// The scene of one knob value on one bench: the bench's overrides, its radius (or the knob's), the knob's.
std::vector<std::string> overridesOf(const BenchSpec& bench, const KnobPoint& p) {
    std::vector<std::string> overrides = bench.overrides;
    char rs[64];
    std::snprintf(rs, sizeof rs, "simulation.particle_radius=%.9g", p.radius > 0 ? p.radius : bench.radius);
    overrides.push_back(rs);
    overrides.insert(overrides.end(), p.overrides.begin(), p.overrides.end());
    return overrides;
}

// Every knob value on its benches, in order. Same resolved scene, same thread count, same binary: same
// result, so a value that equals the scene's default reuses the run (its timing too). Returns the number of
// distinct runs.
std::size_t runSweep(const StudyOptions& opt, const StudyContext& ctx, const StudyRecord& s, std::vector<Row>& rows) {
    std::map<std::string, RunResult> cache;
    std::size_t total = 0, done = 0;
    for (const Knob& k : *s.knobs)
        for (const KnobOnBench& kb : k.runs) total += kb.points.size();
    for (const Knob& k : *s.knobs)
        for (const KnobOnBench& kb : k.runs) {
            const BenchSpec& bench = s.bench(kb.bench);
            for (const KnobPoint& p : kb.points) {
                ++done;
                const std::string path = opt.sourceDir + "/" + bench.scene;
                Row row{&k, &bench, p, {}, false};
                Json scene;
                try {
                    scene = loadScene(path, overridesOf(bench, p));
                } catch (const std::exception& e) {
                    throw StudyInputError(e.what());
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
                        throw StudyInputError(e.what());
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
    return cache.size();
}

// The radius sweep's diff_to_finest: the RMS difference of each run's profile to the finest run of that
// bench (the last point is the finest).
void addDifferenceToFinest(const std::vector<Knob>& knobList, std::vector<Row>& rows) {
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
}

}  // namespace
}  // namespace accuracy_study

int runAccuracyStudy(const StudyOptions& opt) {
    using namespace accuracy_study;
    std::unique_ptr<tbb::global_control> threadLimit;
    if (opt.threads > 0)
        threadLimit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);
    const auto studyStart = std::chrono::steady_clock::now();
    StudyRecord record{&opt, nullptr, nullptr, nullptr, opt.threads > 0 ? opt.threads : tbb::info::default_concurrency(),
                       utcNow(), loadAverage(), "", 0};
    StudyContext ctx;
    try {
        ctx = readReferences(opt);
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
    std::vector<Row> rows;
    record.benches = &benchList;
    record.knobs = &knobList;
    record.rows = &rows;
    std::size_t distinct = 0;
    try {
        distinct = runSweep(opt, ctx, record, rows);
    } catch (const StudyInputError& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitBadInput;
    }
    addDifferenceToFinest(knobList, rows);
    record.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - studyStart).count();
    record.loadEnd = loadAverage();
    try {
        writeStudy(record);
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitWriteFailed;
    }
    std::fprintf(stderr, "study: %zu runs (%zu distinct) in %.0f s; wrote %s/README.md, one CSV per knob and the plots\n",
                 rows.size(), distinct, record.seconds, opt.outDir.c_str());
    return kExitSuccess;
}

}  // namespace swirl
