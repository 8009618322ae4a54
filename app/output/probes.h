// Probes (outputs.probes): what an engineer measures at a point, sampled at each probe set's own rate
// (independent of fps) and written as one CSV per set with units in the header, then plotted.
//
//   pressure (probes_pressure.csv, Pa): the SPH pressure at a point, Shepard-normalised and extrapolated
//     hydrostatically from each particle (Band et al. 2018, "Pressure boundaries for implicit
//     incompressible SPH", eq. 16 without the boundary's own term):
//       p(x) = Σ_j V_j [p_j + ρ_j g·(x − x_j)] W(x − x_j) / Σ_j V_j W(x − x_j),   V_j = m/ρ_j,
//     with p_j = ρ_j² k̄_j / ρ0 and k̄_j the stiffness both solves applied (k_j as in fluid/effects/wall_loads.h),
//     averaged over the steps since the previous sample (fluid/effects/pressure_average.h). A point where the fluid and the walls fill less than half of the kernel
//     (Σ_j V_j W + Σ_b ψ_b W < ½) is in air and reads 0.
//     With `size` > 0 the probe is a wall sensor, a flush-mounted transducer: a face of that edge (a segment
//     in 2D, a square in 3D) on a wall or body surface, `normal` pointing into the fluid, that reads the
//     normal pressure load on the boundary samples behind it (fluid/effects/wall_loads.h) over the wall
//     area they stand for, p = −F·n δ / Σ ψ_b (δ: ψ per area of a flat wall sampled at the fluid's spacing). This is the force the fluid puts on that piece of wall, where the
//     interpolation above would read the row of particles next to the wall, whose κ is 27 % high at rest
//     (Akinci walls push with κ_i alone; tests/unit/hydrostatic_test.cpp).
//   gauges (probes_gauges.csv, m): a wave gauge on the vertical line from `position` up `height` metres; it
//     reads the height above `position` where the fluid's kernel sum Σ_j V_j W(x − x_j) falls through ½ (on
//     a resting lattice, the filled height): by default (`reading` "contiguous") the water standing on the
//     foot, read upwards from 2r above it to the first dry point, as a wire gauge in contact from the floor
//     reads it (spray and jets above an air gap do not count; a film under 2r reads 0); with "highest" the
//     highest wet point on the line, spray included (a gauge hanging from above).
//   forces (probes_forces.csv, N and N m; per metre of depth in 2D): the pressure force and moment on the
//     boundary samples inside a box (fluid/effects/wall_loads.h), e.g. a wall panel or a static body, averaged
//     over the steps since the previous sample, as the wall sensors are.
//
// Each CSV is rewritten whole and atomically at every frame and at the end (after a crash it holds the
// samples up to the last frame); a resumed run keeps the rows up to the checkpoint's time. At the end of a
// run `probes.gp` is written, and gnuplot (when installed and `plot` is true) draws probes_SET.png, one
// panel per probe, with the columns of the user's experiment CSV (header `time_s,NAME,...`, NAME a
// probe's name; lines starting with # before the header are skipped) overlaid as points.
#pragma once

#include "app/scene/scene.h"
#include "fluid/neighborhood.h"
#include "fluid/simulation.h"

#include <string>
#include <vector>

namespace swirl {

class PressureAverage;
class WallLoads;

// The points a wave gauge samples its line at: start + i step above its foot, i = 0 … steps (m; probes.cpp).
struct GaugeLine {
    double start = 0, step = 0;
    int steps = -1;  // −1: no point (a line shorter than its start)
    int points() const { return steps + 1; }
};

class ProbeWriter {
public:
    // `sim` must have the WallLoads effect when `s.forces` is not empty (buildScene adds it).
    ProbeWriter(std::string outDir, ProbeSettings s, Simulation& sim);
    // After every step: takes the samples due at the step's end.
    void afterStep(Simulation& sim, double stepStart);
    // Rewrites the CSV files in the output directory (every frame, and at the end), or in `dir`.
    void write() const { write(dir_); }
    void write(const std::string& dir) const;
    // At the end of the run: write(), the gnuplot script, and the plots when `plot` (default: the settings')
    // and gnuplot is installed.
    void finish() const { finish(dir_, s_.plot); }
    void finish(const std::string& dir, bool plot) const;
    // A resumed run: keeps the rows of existing CSVs up to `time` (s).
    void resume(double time);

    // For tests and the Python module: the latest sample of each probe (Pa, m; a force probe's load in the
    // scene's WallLoads effect, in the order of ProbeSettings::forces), and the settings.
    const std::vector<double>& lastPressures() const { return lastPressure_; }
    const std::vector<double>& lastGaugeHeights() const { return lastGauge_; }
    const RegionLoad& lastLoad(std::size_t force) const;
    const ProbeSettings& settings() const { return s_; }

private:
    struct Column {
        std::string header, probe, unit;  // "P1_Pa", "P1", "Pa"
    };
    struct Table {
        std::string file, rows;
        std::vector<Column> columns;  // after time_s
        bool empty() const { return columns.empty(); }
        void add(const std::string& probe, const std::string& unit) { columns.push_back({probe + "_" + unit, probe, unit}); }
        std::string header() const;
    };
    void samplePressures(const Simulation& sim);
    void sampleGauges(const Simulation& sim);
    void sampleForces(const Simulation& sim);
    void buildGrids(const Simulation& sim);
    std::string gnuplotScript() const;

    std::string dir_;
    ProbeSettings s_;
    const WallLoads* loads_ = nullptr;
    PressureAverage* average_ = nullptr;  // the point probes' window means (restarted after each sample)
    Table pressure_, gauges_, forces_;
    double wallThickness_ = 0;  // m: δ, the boundary volume ψ per wall area of a flat sample lattice (probes.cpp)
    std::vector<int> pressureRegion_;  // per pressure probe: its WallLoads region (a wall sensor), or −1 (a point)
    std::vector<double> lastPressure_, lastGauge_;
    CellGrid fluidGrid_, boundaryGrid_;
    std::vector<double> sums_, fills_;  // a sample's sums before the reduction over processes (reused)
    std::vector<GaugeLine> lines_;       // each gauge's sample points at the last sample
    long gridStep_ = -1;  // the step the grids were built after
};

}  // namespace swirl
