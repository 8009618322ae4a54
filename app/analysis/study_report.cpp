#include "app/analysis/study_internal.h"

#include "app/output/file_util.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

namespace swirl::accuracy_study {

namespace fs = std::filesystem;

const std::vector<std::string>& measureColumns() {
    static const std::vector<std::string> m = {
        "density_error_avg_percent", "density_error_max_percent", "front_error_rms", "front_error_max",
        "pressure_error_mean",       "pressure_error_worst",      "ghia_u_l2",       "ghia_u_max",
        "ghia_v_l2",                 "ghia_v_max",                "diff_to_finest"};
    return m;
}

namespace {

std::string number(double v) {
    if (!std::isfinite(v)) return "";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return buf;
}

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

}  // namespace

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

namespace {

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

bool gnuplotAvailable() { return std::system("gnuplot --version >/dev/null 2>&1") == 0; }

double costPerSimulatedSecond(const RunResult& r, double seconds) { return r.simSeconds > 0 ? seconds / r.simSeconds : kNaN; }

// <knob id>.csv: one line per run of the knob, its cost and every measure.
void writeKnobCsvs(const StudyRecord& s) {
    for (const Knob& k : *s.knobs) {
        std::string csv = "scene,value,particle_radius_m,particles,wall_s_per_simulated_s,wall_s,simulated_s,steps,"
                          "pressure_iterations_per_step,divergence_iterations_per_step,pressure_capped_steps,cpu_s_per_simulated_s";
        for (const std::string& m : measureColumns()) csv += "," + m;
        csv += ",status\n";
        for (const Row& row : *s.rows) {
            if (row.knob != &k) continue;
            const RunResult& r = row.result;
            csv += std::string(row.bench->id) + "," + row.point.label + "," + number(r.radius) + "," +
                   std::to_string(r.particles) + "," + number(costPerSimulatedSecond(r, r.wallSeconds)) + "," +
                   number(r.wallSeconds) + "," + number(r.simSeconds) + "," + std::to_string(r.steps) + "," +
                   number(r.pressureIterations) + "," + number(r.divergenceIterations) + "," +
                   std::to_string(r.cappedSteps) + "," + number(costPerSimulatedSecond(r, r.cpuSeconds));
            for (const std::string& m : measureColumns()) {
                const auto it = r.measures.find(m);
                csv += "," + (it == r.measures.end() ? std::string() : number(it->second));
            }
            csv += "," + std::string(r.ok ? "ok" : "failed: " + r.failure) + "\n";
        }
        writeFileAtomically(s.options->outDir + "/" + k.id + ".csv", csv);
    }
}

// The report's head: the command, the machine, its load, and how to read the timings.
void writeMachine(const StudyRecord& s, std::ostringstream& md) {
    const StudyOptions& opt = *s.options;
    md << "# What accuracy costs in time" << (opt.quick ? " (quick run: tiny sizes, not for reading)" : "") << "\n\n";
    md << "Written by `" << (opt.command.empty() ? std::string("swirl study accuracy") : opt.command) << "`.\n\n";
    md << "| | |\n|---|---|\n";
    md << "| date | " << s.dateStart << " |\n";
    md << "| CPU | " << readFirstLine("/proc/cpuinfo", "model name") << " |\n";
    md << "| cores (hardware threads) | " << std::thread::hardware_concurrency() << " |\n";
    md << "| worker threads | " << s.threads << " |\n";
    md << "| load average (1 / 5 / 15 min) at start | " << s.loadStart << " |\n";
    md << "| load average at end | " << s.loadEnd << " |\n";
    char wallText[64];
    std::snprintf(wallText, sizeof wallText, "%.0f s", s.seconds);
    md << "| study wall time | " << wallText << " |\n";
    md << "| compiler | " << "GCC " << __VERSION__ << " |\n\n";
    md << "Wall time per simulated second is the time inside `Simulation::step` only (measures and I/O are "
          "outside it); CPU s / sim s is the process CPU time (all threads) over the same steps, which other "
          "jobs on the machine disturb less than the wall time. The machine may be shared with other jobs (see the load average): timings are upper "
          "bounds with ±20 % noise; compare rows of one table, which ran minutes apart, with that in mind. "
          "A value equal to the scene's default reuses that run (same scene, threads and binary give the same "
          "result).\n\n";
}

// What each reference scene is and what it measures.
void writeBenchTable(const StudyRecord& s, std::ostringstream& md) {
    md << "## Reference scenes\n\n| scene | file | run | measures |\n|---|---|---|---|\n";
    for (const BenchSpec& b : *s.benches) {
        const char* measures = "";
        switch (b.which) {
            case Bench::DamBreak:
                measures = "front x/L (front = rightmost particle that is not spray, i.e. has ≥ 7 fluid + boundary "
                           "neighbors, + r) against the experiment of Koshizuka & Oka (1996, "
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
}

// One table per knob and bench: the knob's values, their cost and errors.
void writeKnobTables(const StudyRecord& s, std::ostringstream& md) {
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
    for (const Knob& k : *s.knobs) {
        md << "## " << k.title << ": `" << k.key << "`\n\n" << k.why << ". Data: `" << k.id << ".csv`.\n\n";
        for (const KnobOnBench& kb : k.runs) {
            const BenchSpec& b = s.bench(kb.bench);
            std::vector<std::string> used;
            for (const std::string& m : measureColumns())
                for (const Row& row : *s.rows)
                    if (row.knob == &k && row.bench->which == kb.bench && row.result.measures.count(m) &&
                        std::find(used.begin(), used.end(), m) == used.end())
                        used.push_back(m);
            md << "**" << b.title << "**\n\n| value | particles | wall s / sim s | CPU s / sim s | steps | "
                  "p iter / step | div iter / step";
            for (const std::string& m : used) md << " | " << measureHeader(m);
            md << " |\n|---|---|---|---|---|---|---";
            for (std::size_t i = 0; i < used.size(); ++i) md << "|---";
            md << "|\n";
            for (const Row& row : *s.rows) {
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
}

// plots/<measure>.csv and accuracy.gp (one plot per error measure); returns the PNGs the script draws.
std::vector<std::string> writePlotData(const StudyRecord& s) {
    // Plot data and script.
    fs::create_directories(fs::path(s.options->outDir) / "plots");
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
        for (const Knob& k : *s.knobs) {
            bool any = false;
            for (const Row& row : *s.rows) {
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
        writeFileAtomically(s.options->outDir + "/" + datName, dat.str());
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
    writeFileAtomically(s.options->outDir + "/accuracy.gp", gp.str());
    return pngs;
}

// Runs gnuplot on the script when it is installed and wanted; returns the report's note on the plots.
std::string drawPlots(const StudyRecord& s, const std::vector<std::string>& pngs) {
    std::string plotNote;
    if (!s.options->plot) {
        plotNote = "Plots were not drawn (disabled); `gnuplot accuracy.gp` in this folder draws them.";
    } else if (!gnuplotAvailable()) {
        plotNote = "gnuplot is not installed, so no PNG plots were drawn; `gnuplot accuracy.gp` in this folder "
                   "draws them from `plots/*.csv` (Debian: `apt-get install gnuplot-nox`).";
        std::cerr << "study: gnuplot not found: wrote " << s.options->outDir << "/accuracy.gp and plots/*.csv, no PNGs\n";
    } else {
        const std::string cmd = "cd " + shellQuote(s.options->outDir) + " && gnuplot accuracy.gp";
        const int rc = std::system(cmd.c_str());
        int drawn = 0;
        for (const std::string& p : pngs) {
            const fs::path tmp = fs::path(s.options->outDir) / (p + ".png.tmp"), png = fs::path(s.options->outDir) / (p + ".png");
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
    return plotNote;
}

}  // namespace

const BenchSpec& StudyRecord::bench(Bench b) const {
    for (const BenchSpec& spec : *benches)
        if (spec.which == b) return spec;
    return benches->front();
}

void writeStudy(const StudyRecord& s) {
    const std::string& dir = s.options->outDir;
    writeKnobCsvs(s);
    std::ostringstream md;
    writeMachine(s, md);
    writeBenchTable(s, md);
    writeKnobTables(s, md);
    const std::vector<std::string> pngs = writePlotData(s);
    md << "## Plots\n\n" << drawPlots(s, pngs) << "\n\n";
    for (const std::string& p : pngs)
        if (fs::exists(fs::path(dir) / (p + ".png"))) md << "![" << p << "](" << p << ".png)\n\n";
    writeFileAtomically(dir + "/README.md", md.str());
}

}  // namespace swirl::accuracy_study
