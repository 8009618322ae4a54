#include "app/output/probes.h"

#include "app/output/file_util.h"
#include "fluid/effects/pressure_average.h"
#include "fluid/effects/wall_loads.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace swirl {

namespace {

// f(particle id, x − x_j) for every particle of `grid` closer than h to x (the grid's cells have edge h).
template <class F>
void forEachWithin(const CellGrid& grid, const Vec3& x, Real h, F&& f) {
    Index begin[CellGrid::kMaxRuns], end[CellGrid::kMaxRuns];
    const int runs = grid.candidateRuns(x, h, 1, begin, end);
    const Real h2 = h * h;
    for (int r = 0; r < runs; ++r)
        for (Index k = begin[r]; k < end[r]; ++k) {
            const Vec3 d = x - grid.sortedPosition(k);
            if (d.squaredNorm() < h2) f(grid.sortedIds()[k], d);
        }
}

// δ = ψ / A of a flat wall sampled on a square lattice at the fluid's spacing s (A = s^(d−1) per sample,
// ψ = 1 / Σ_k W_bk as fluid/boundary.h computes it), m. Where samples are denser (box faces whose length is not a
// multiple of s, meshes) ψ shrinks with the area each one stands for, so Σ ψ_b / δ is the sampled area.
double sampleThickness(const Simulation& sim) {
    const double s = sim.settings().spacing();
    const CubicSplineKernel& W = sim.kernel();
    const int reach = int(std::ceil(W.supportRadius() / s)) + 1;
    double sum = 0;
    for (int i = -reach; i <= reach; ++i)
        for (int j = sim.dimension() == 3 ? -reach : 0; j <= (sim.dimension() == 3 ? reach : 0); ++j)
            sum += W.W(Vec3(Real(i * s), Real(j * s), 0));
    return (1 / sum) / std::pow(s, sim.dimension() - 1);
}

// The gauge readings (m above the foot) from the fluid's fill c(y) = Σ_j V_j W along the line, sampled every
// ds, the surface being where c falls through ½ (linear between samples). The fill is taken at every point of the
// line first (so that processes sharing the fluid can sum theirs), then read.
// The highest wet point: from the top down to the first c ≥ ½.
GaugeLine highestLine(const WaveGauge& g, double ds) {
    const int steps = std::max(1, int(std::ceil(g.height / ds)));
    return {0.0, g.height / steps, steps};
}
double highestWetPoint(const WaveGauge& g, const GaugeLine& line, const double* c) {
    double above = c[line.steps];
    if (above >= 0.5) return g.height;
    for (int i = line.steps - 1; i >= 0; --i) {
        if (c[i] >= 0.5) return i * line.step + line.step * (c[i] - 0.5) / (c[i] - above);
        above = c[i];
    }
    return 0;
}
// The water standing on the foot: from `start` above it (one particle diameter: the fill at a wall is about ½
// wet or dry, the fluid's own kernel being cut by it) up to the first c < ½; 0 when dry there (or a film
// thinner than `start`).
GaugeLine standingLine(const WaveGauge& g, double ds, double start) {
    if (start >= g.height) return {};
    const int steps = std::max(1, int(std::ceil((g.height - start) / ds)));
    return {start, (g.height - start) / steps, steps};
}
double standingWater(const WaveGauge& g, const GaugeLine& line, const double* c) {
    if (line.steps < 0) return 0;
    double below = c[0];
    if (below < 0.5) return 0;
    for (int i = 1; i <= line.steps; ++i) {
        const double y = line.start + i * line.step;
        if (c[i] < 0.5) return y - line.step + line.step * (below - 0.5) / (below - c[i]);
        below = c[i];
    }
    return g.height;
}

std::string csvNumber(double v) {
    std::ostringstream s;
    s.precision(9);
    s << (v == 0 ? 0.0 : v);  // no "-0"
    return s.str();
}

// Sample times with 12 significant digits, so that a resumed run tells the rows up to its checkpoint's time from
// those after it: they resolve 1e-9 s at 1000 s of simulated time, far below any step a scene takes.
std::string csvTime(double t) {
    std::ostringstream s;
    s.precision(12);
    s << t;
    return s.str();
}

std::string shellQuote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::vector<std::string> splitCsvLine(const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    return cells;
}

}  // namespace

std::string ProbeWriter::Table::header() const {
    std::string h = "time_s";
    for (const Column& c : columns) h += "," + c.header;
    return h;
}

ProbeWriter::ProbeWriter(std::string outDir, ProbeSettings s, Simulation& sim) : dir_(std::move(outDir)), s_(std::move(s)) {
    pressure_.file = "probes_pressure.csv";
    int wallRegion = int(s_.forces.size());  // probeLoadRegions' order: the force boxes, then the sensor faces
    for (const PressureProbe& p : s_.pressure) {
        pressure_.add(p.name, "Pa");
        pressureRegion_.push_back(p.onWall() ? wallRegion++ : -1);
    }
    lastPressure_.assign(s_.pressure.size(), 0.0);
    wallThickness_ = sampleThickness(sim);
    gauges_.file = "probes_gauges.csv";
    for (const WaveGauge& g : s_.gauges) gauges_.add(g.name, "m");
    lastGauge_.assign(s_.gauges.size(), 0.0);
    forces_.file = "probes_forces.csv";
    if (std::find(pressureRegion_.begin(), pressureRegion_.end(), -1) != pressureRegion_.end()) {
        average_ = sim.findEffect<PressureAverage>();
        if (!average_) throw std::logic_error("pressure point probes need the PressureAverage effect (buildScene adds it)");
    }
    if (wallRegion > 0) {
        loads_ = sim.findEffect<const WallLoads>();
        if (!loads_ || loads_->regions().size() != std::size_t(wallRegion))
            throw std::logic_error("force probes and wall pressure sensors need the WallLoads effect of probeLoadRegions (buildScene adds it)");
    }
    const bool twoD = sim.dimension() == 2;
    const std::string fu = twoD ? "N_per_m" : "N", mu = twoD ? "Nm_per_m" : "Nm";
    for (const ForceProbe& f : s_.forces) {
        for (const char* a : {"x", "y", "z"})
            if (!twoD || std::string(a) != "z") forces_.add(f.name + "_F" + a, fu);
        for (const char* a : {"x", "y", "z"})
            if (!twoD || std::string(a) == "z") forces_.add(f.name + "_M" + a, mu);
    }
}

const RegionLoad& ProbeWriter::lastLoad(std::size_t force) const {
    if (!loads_ || force >= s_.forces.size()) throw std::out_of_range("no force probe " + std::to_string(force));
    return loads_->loads()[force];
}

void ProbeWriter::afterStep(Simulation& sim, double stepStart) {
    const double t = sim.time();
    if (!pressure_.empty() && SampleClock{s_.pressureRateHz}.dueAtEndOf(stepStart, t)) {
        samplePressures(sim);
        if (average_) average_->restart(sim);
    }
    if (!gauges_.empty() && SampleClock{s_.gaugeRateHz}.dueAtEndOf(stepStart, t)) sampleGauges(sim);
    if (!forces_.empty() && SampleClock{s_.forceRateHz}.dueAtEndOf(stepStart, t)) sampleForces(sim);
}

// Grids of the fluid and boundary positions as they are now (the step's own search saw them a Δt ago).
void ProbeWriter::buildGrids(const Simulation& sim) {
    if (gridStep_ == sim.stepCount()) return;
    const GridSpec spec = GridSpec::covering(sim.settings().domain, sim.kernel().supportRadius(), sim.dimension());
    // This process's own particles (all when alone): the sums below are then summed over the processes.
    fluidGrid_.build(spec, sim.fluid().get<Vec3>("x").data(), sim.ownedCount());
    boundaryGrid_.build(spec, sim.boundary().get<Vec3>("x").data(), sim.boundary().size());
    gridStep_ = sim.stepCount();
}

void ProbeWriter::samplePressures(const Simulation& sim) {
    buildGrids(sim);
    const auto& F = sim.fluid();
    const Real* rho = F.get<Real>("density").data();
    // p_j from the mean k_j over the steps since the last sample (fluid/effects/pressure_average.h): a sample
    // follows a step, so the window holds at least that step.
    const Real* impulse = average_ ? F.get<Real>(PressureAverage::kField).data() : nullptr;
    const double perWindow = average_ ? 1 / average_->window() : 0.0;
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const double m = sim.particleMass(), rho0 = sim.restDensity();
    const Vec3d g = sim.gravity();
    const CubicSplineKernel& kernel = sim.kernel();
    const Real h = kernel.supportRadius();
    // Per point probe: Σ V_j [p_j + ρ_j g·(x − x_j)] W and Σ V_j W over the fluid (summed over the processes that
    // share it), and the walls' Σ ψ_b W (every process has all the walls).
    auto sumsAt = [&](const Vec3d& at, double* sums) {
        forEachWithin(fluidGrid_, at.cast<Real>(), h, [&](Index j, const Vec3& d) {
            const double W = kernel.W(d), rj = rho[j], V = m / rj;
            const double pj = rj * rj * perWindow * double(impulse[j]) / rho0;
            sums[0] += V * (pj + rj * g.dot(d.cast<double>())) * W;
            sums[1] += V * W;
        });
        double fill = 0;
        forEachWithin(boundaryGrid_, at.cast<Real>(), h, [&](Index b, const Vec3& d) { fill += double(psi[b]) * kernel.W(d); });
        return fill;
    };
    const std::size_t n = s_.pressure.size();
    sums_.assign(2 * n, 0.0);
    fills_.assign(n, 0.0);
    for (std::size_t k = 0; k < n; ++k)
        if (pressureRegion_[k] < 0) fills_[k] = sumsAt(s_.pressure[k].position, &sums_[2 * k]);
    sim.sumOverProcesses(sums_.data(), int(sums_.size()));
    auto pressureAt = [&](std::size_t k) {
        const double num = sums_[2 * k], den = sums_[2 * k + 1];
        return den > 0 && den + fills_[k] >= 0.5 ? num / den : 0.0;
    };
    // A wall sensor: the normal load on the samples behind its face over the area they stand for, Σ ψ_b / δ.
    auto wallPressure = [&](std::size_t k) {
        const RegionLoad& l = loads_->loads()[std::size_t(pressureRegion_[k])];
        return l.sampleVolume > 0 ? -l.force.dot(s_.pressure[k].normal.normalized()) * wallThickness_ / l.sampleVolume : 0.0;
    };
    std::string row = csvTime(sim.time());
    for (std::size_t k = 0; k < s_.pressure.size(); ++k) {
        lastPressure_[k] = pressureRegion_[k] >= 0 ? wallPressure(k) : pressureAt(k);
        row += "," + csvNumber(lastPressure_[k]);
    }
    pressure_.rows += row + "\n";
}

void ProbeWriter::sampleGauges(const Simulation& sim) {
    buildGrids(sim);
    const Real* rho = sim.fluid().get<Real>("density").data();
    const double m = sim.particleMass();
    const CubicSplineKernel& kernel = sim.kernel();
    const Real h = kernel.supportRadius();
    const double r = sim.settings().particleRadius, ds = 0.5 * r;
    auto filled = [&](const Vec3d& at) {  // Σ_j V_j W(x − x_j): 1 inside the fluid, ½ at its surface
        double c = 0;
        forEachWithin(fluidGrid_, at.cast<Real>(), h, [&](Index j, const Vec3& d) { c += m / rho[j] * kernel.W(d); });
        return c;
    };
    // Every gauge's fill at every point of its line, summed over the processes in one reduction, then read.
    lines_.clear();
    std::size_t points = 0;
    for (const WaveGauge& gauge : s_.gauges) {
        lines_.push_back(gauge.highest ? highestLine(gauge, ds) : standingLine(gauge, ds, 2 * r));
        points += std::size_t(lines_.back().points());
    }
    sums_.assign(points, 0.0);
    for (std::size_t k = 0, at = 0; k < s_.gauges.size(); at += std::size_t(lines_[k].points()), ++k)
        for (int i = 0; i < lines_[k].points(); ++i)
            sums_[at + std::size_t(i)] = filled(s_.gauges[k].foot + Vec3d(0, lines_[k].start + i * lines_[k].step, 0));
    sim.sumOverProcesses(sums_.data(), int(sums_.size()));
    std::string row = csvTime(sim.time());
    for (std::size_t k = 0, at = 0; k < s_.gauges.size(); at += std::size_t(lines_[k].points()), ++k) {
        const WaveGauge& gauge = s_.gauges[k];
        const double* c = sums_.data() + at;
        lastGauge_[k] = gauge.highest ? highestWetPoint(gauge, lines_[k], c) : standingWater(gauge, lines_[k], c);
        row += "," + csvNumber(lastGauge_[k]);
    }
    gauges_.rows += row + "\n";
}

void ProbeWriter::sampleForces(const Simulation& sim) {
    std::string row = csvTime(sim.time());
    const bool twoD = sim.dimension() == 2;
    for (std::size_t k = 0; k < s_.forces.size(); ++k) {
        const RegionLoad& l = loads_->loads()[k];
        for (int a = 0; a < (twoD ? 2 : 3); ++a) row += "," + csvNumber(l.force[a]);
        for (int a = twoD ? 2 : 0; a < 3; ++a) row += "," + csvNumber(l.moment[a]);
    }
    forces_.rows += row + "\n";
}

void ProbeWriter::write(const std::string& dir) const {
    for (const Table* t : {&pressure_, &gauges_, &forces_})
        if (!t->empty()) writeFileAtomically(dir + "/" + t->file, t->header() + "\n" + t->rows);
}

void ProbeWriter::resume(double time) {
    for (Table* t : {&pressure_, &gauges_, &forces_}) {
        if (t->empty()) continue;
        t->rows.clear();
        std::ifstream in(dir_ + "/" + t->file);
        std::string line;
        if (!std::getline(in, line)) continue;  // no file yet, or empty
        while (std::getline(in, line)) {
            if (line.empty()) continue;
            if (std::stod(line.substr(0, line.find(','))) > time * (1 + 1e-11) + 1e-15) break;  // csvTime's rounding
            t->rows += line + "\n";
        }
    }
}

void ProbeWriter::finish(const std::string& dir, bool plot) const {
    write(dir);
    writeFileAtomically(dir + "/probes.gp", gnuplotScript());
    if (!plot) return;
    if (std::system("gnuplot --version >/dev/null 2>&1") != 0) {
        std::cerr << "swirl: gnuplot not found: wrote " << dir << "/probes.gp and the probe CSVs, no plots "
                  << "(Debian: apt-get install gnuplot-nox)\n";
        return;
    }
    const std::string cmd = "cd " + shellQuote(dir) + " && gnuplot probes.gp >/dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) {
        std::cerr << "swirl: gnuplot failed on " << dir << "/probes.gp; the probe CSVs are written\n";
        return;
    }
    namespace fs = std::filesystem;
    for (const Table* t : {&pressure_, &gauges_, &forces_}) {
        if (t->empty()) continue;
        const std::string png = dir + "/" + t->file.substr(0, t->file.size() - 4) + ".png";
        std::error_code ec;
        if (fs::exists(png + ".tmp", ec)) fs::rename(png + ".tmp", png, ec);
    }
}

// One PNG per probe set (written to NAME.png.tmp, renamed when gnuplot is done), one panel per column.
std::string ProbeWriter::gnuplotScript() const {
    std::vector<std::string> experiment;
    if (!s_.experimentCsv.empty()) {
        std::ifstream in(s_.experimentCsv);
        std::string header;
        while (std::getline(in, header) && header.rfind('#', 0) == 0) {}  // comment lines first, as gnuplot skips them
        if (in || !header.empty()) experiment = splitCsvLine(header);
    }
    std::ostringstream gp;
    gp << "# gnuplot script written by swirl run; run from this folder: gnuplot probes.gp\n"
          "set datafile separator ','\nset key autotitle columnhead\nset grid\n"
          "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo noenhanced size 1000,700 font ',10' } "
          "else { set terminal png size 1000,700 }\n";
    for (const Table* t : {&pressure_, &gauges_, &forces_}) {
        if (t->empty()) continue;
        const int panels = int(t->columns.size()), cols = panels <= 1 ? 1 : panels <= 4 ? 2 : 3;
        const int rows = (panels + cols - 1) / cols;
        gp << "set output '" << t->file.substr(0, t->file.size() - 4) << ".png.tmp'\n"
           << "set multiplot layout " << rows << "," << cols << "\n";
        for (const Column& c : t->columns) {
            const std::string unit = c.unit == "N_per_m" ? "N/m" : c.unit == "Nm_per_m" ? "N m/m" : c.unit == "Nm" ? "N m" : c.unit;
            gp << "set title '" << c.probe << "'\nset xlabel 't (s)'\nset ylabel '" << unit << "'\n"
               << "plot '" << t->file << "' using 'time_s':'" << c.header << "' with lines lw 1 title 'swirl'";
            for (const std::string& e : experiment)
                if (e == c.header || e == c.probe)
                    gp << ", '" << s_.experimentCsv << "' using 'time_s':'" << e << "' with points pt 7 ps 0.6 title 'experiment'";
            gp << "\n";
        }
        gp << "unset multiplot\nset output\n";
    }
    return gp.str();
}

}  // namespace swirl
