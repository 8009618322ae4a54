// What the output files hold, read back after a run of a scene whose state is known: a block moving uniformly
// in zero gravity, a block in free fall, a resting column, a body on a kinematic path, and a stirred micropolar
// tank whose written columns are compared with the state they were written from. Most runs go through the CLI
// (`swirl run --summary`), as a user's would; the frame-average and column-equality checks step the
// simulation in the test, through the same writers the run loop calls.
#include "app/output/body_writer.h"
#include "app/output/ply_writer.h"
#include "coupling/rigid_coupling.h"
#include "cli_process.h"
#include "test_util.h"

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/Interpolation.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

using namespace swirl;
namespace fs = std::filesystem;

namespace {

constexpr double kRho0 = 1000, kG = 9.81;

// Every float column of a binary little-endian PLY vertex element, by name, in file order.
struct PlyTable {
    std::vector<std::string> names;
    std::size_t rows = 0;
    std::vector<float> values;  // row-major
    float at(std::size_t row, const std::string& name) const {
        const auto it = std::find(names.begin(), names.end(), name);
        if (it == names.end()) throw std::runtime_error("no PLY column " + name);
        return values[row * names.size() + std::size_t(it - names.begin())];
    }
};

PlyTable readPly(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path.string() + ": cannot open");
    PlyTable t;
    std::string line;
    std::getline(in, line);
    if (line != "ply") throw std::runtime_error(path.string() + ": not a PLY file");
    while (std::getline(in, line) && line != "end_header") {
        std::istringstream ls(line);
        std::string word, type, name;
        ls >> word;
        if (word == "format" && (ls >> type, type != "binary_little_endian")) throw std::runtime_error("format " + type);
        if (word == "element") ls >> type >> t.rows;
        if (word == "property") {
            ls >> type >> name;
            if (type != "float") throw std::runtime_error("property " + name + " is " + type);
            t.names.push_back(name);
        }
    }
    t.values.resize(t.rows * t.names.size());
    in.read(reinterpret_cast<char*>(t.values.data()), std::streamsize(t.values.size() * sizeof(float)));
    if (!in) throw std::runtime_error(path.string() + ": shorter than its header says");
    return t;
}

PlyTable parsePly(const std::string& bytes, const fs::path& scratch) {
    std::ofstream(scratch, std::ios::binary) << bytes;
    return readPly(scratch);
}

Json readJson(const fs::path& path) {
    std::ifstream in(path);
    return Json::parse(in);
}

// bodies.csv: header names, and the rows as strings (the name and type columns are not numbers).
struct Csv {
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
    double number(std::size_t row, const std::string& column) const {
        const auto it = std::find(header.begin(), header.end(), column);
        if (it == header.end()) throw std::runtime_error("no CSV column " + column);
        return std::stod(rows.at(row).at(std::size_t(it - header.begin())));
    }
};

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    return out;
}

Csv parseCsv(const std::string& text) {
    std::istringstream in(text);
    Csv c;
    std::string line;
    std::getline(in, line);
    c.header = split(line);
    while (std::getline(in, line))
        if (!line.empty()) c.rows.push_back(split(line));
    return c;
}

std::string readText(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

fs::path freshDir(const std::string& name) {
    const fs::path d = test::scratchPath("output_content_" + name);
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

// Runs `swirl run` on the scene (written to dir/scene.json) with --summary; returns its exit code.
test::ProcessResult runScene(const Json& scene, const fs::path& dir) {
    std::ofstream(dir / "scene.json") << scene.dump(2);
    return test::runSwirl({"run", (dir / "scene.json").string(), "--out", (dir / "out").string(), "--quiet",
                           "--threads", "2", "--summary", (dir / "out" / "summary.json").string()},
                          dir / "log.txt");
}

const std::vector<std::string> kBaseColumns = {"x", "y", "z", "vx", "vy", "vz", "density", "pressure"};

// A free block (no walls) of side `side` (m) at the origin, on the lattice of spacing 2r, with `velocity`.
Json freeBlock(int dimension, double r, double side, const std::vector<double>& velocity, double endTime, double fps) {
    Json s;
    s["name"] = "output_content";
    s["simulation"] = {{"dimension", dimension}, {"particle_radius", r}, {"end_time", endTime}, {"fps", fps}};
    std::vector<double> lo(dimension, 0.0), hi(dimension, side), dlo(dimension, -0.5), dhi(dimension, 1.0);
    s["simulation"]["domain"] = {{"min", dlo}, {"max", dhi}};
    s["fluid"]["blocks"] = Json::array({{{"min", lo}, {"max", hi}, {"velocity", velocity}}});
    s["effects"] = Json::object();
    s["outputs"]["particles"] = {{"format", "ply"}};
    return s;
}

}  // namespace

// A 3D block (10³ particles, r = 5 mm) moving at v = (1, 0, 0) in zero gravity, with no walls: nothing acts on
// it, so after 0.05 s every particle still moves at exactly v, sits 0.05 m further on its lattice, the interior
// has ρ0, the summary's kinetic energy is ½ N m |v|², and the VDB surface's face has moved with it.
TEST(OutputContent, UniformlyMovingBlockInZeroGravityKeepsItsVelocityDensityEnergyAndSurface) {
    const double r = 0.005, side = 0.1, t = 0.05;
    Json scene = freeBlock(3, r, side, {1.0, 0.0, 0.0}, t, 1 / t);
    scene["outputs"]["vdb"] = Json::object();
    const fs::path dir = freshDir("moving_block");
    const test::ProcessResult run = runScene(scene, dir);
    ASSERT_EQ(run.exitCode, 0) << run.output;
    const BuiltScene built = test::buildFromJson(scene);  // the particle mass the run used
    const double m = built.simulation->particleMass();
    const std::size_t n = 1000;

    // The summary: counts, steps, frames (t = 0 and t = 0.05 s), energy and momentum of the block.
    const Json sum = readJson(dir / "out" / "summary.json");
    EXPECT_EQ(sum["fluid_particles"].get<std::size_t>(), n);
    EXPECT_EQ(sum["boundary_particles"].get<std::size_t>(), 0u);
    EXPECT_EQ(sum["frames_written"].get<int>(), 2);
    // Δt = 0.4 · 2r / |v| = 4 ms (CFL): eleven steps, then the last 6 ms in two halves so as to land on t.
    EXPECT_EQ(sum["steps"].get<long>(), 13);
    EXPECT_NEAR(sum["simulated_seconds"].get<double>(), t, 1e-12);
    // ½ N m |v|², the velocities being float: relative error ~1e-7, 1e-6 leaves margin.
    EXPECT_NEAR(sum["kinetic_energy"].get<double>(), 0.5 * n * m, 1e-6 * 0.5 * n * m);
    EXPECT_NEAR(sum["linear_momentum"][0].get<double>(), n * m, 1e-6 * n * m);
    EXPECT_NEAR(sum["linear_momentum"][1].get<double>(), 0.0, 1e-6 * n * m);
    // The solver's round-off moves a particle by a few 1e-6 m/s (measured: 2.0e-6): 1e-5 leaves margin.
    EXPECT_NEAR(sum["max_speed"].get<double>(), 1.0, 1e-5);
    EXPECT_FALSE(sum["nan_detected"].get<bool>());

    // The last frame's particles.
    const PlyTable ply = readPly(dir / "out" / "particles.0002.ply");
    EXPECT_EQ(ply.names, kBaseColumns);  // no micropolar: no ω columns
    ASSERT_EQ(ply.rows, n);
    const double h = 4 * r;
    std::size_t interior = 0;
    double worstPressure = 0;
    for (std::size_t i = 0; i < n; ++i) {
        // v is exact up to the float columns and the solver's round-off (measured: at most 2.0e-6 m/s).
        EXPECT_NEAR(ply.at(i, "vx"), 1.0, 1e-5) << i;
        EXPECT_NEAR(ply.at(i, "vy"), 0.0, 1e-5) << i;
        EXPECT_NEAR(ply.at(i, "vz"), 0.0, 1e-5) << i;
        // On the lattice of spacing 2r, shifted by v t: x − v t − r is a multiple of 2r (float positions: 1e-5 m).
        const double px = ply.at(i, "x") - t, py = ply.at(i, "y"), pz = ply.at(i, "z");
        for (double c : {px, py, pz}) {
            const double k = (c - r) / (2 * r);
            EXPECT_NEAR(k, std::round(k), 1e-3) << i;
            EXPECT_GE(std::round(k), 0);
            EXPECT_LE(std::round(k), 9);
        }
        // A full kernel support inside the block: ρ0 within the density solve's tolerance (0.01 % by default).
        const bool inner = std::min({px, py, pz}) >= h && std::max({px, py, pz}) <= side - h;
        if (inner) {
            ++interior;
            EXPECT_NEAR(ply.at(i, "density"), kRho0, 1e-4 * kRho0) << i;
        }
        worstPressure = std::max(worstPressure, double(std::abs(ply.at(i, "pressure"))));
    }
    EXPECT_EQ(interior, 216u);  // 6³ centres at least h from every face
    // Nothing compresses the block: p ≈ 0 against its dynamic pressure ½ ρ0 |v|² = 500 Pa (measured: 0.019 Pa,
    // the CG's round-off).
    EXPECT_LT(worstPressure, 1e-3 * 0.5 * kRho0);

    // The VDB surface: its zero crossing along the block's centre line lies at the faces, x = v t and
    // side + v t (the level set puts a flat face r beyond the outermost centres, where the block's face is),
    // within one voxel (r; measured 0.49 r beyond the faces with the default zhu_bridson surface, 0.43 r inside
    // them with spheres, on this 10-particle block); inside it is negative.
    openvdb::initialize();
    openvdb::io::File file((dir / "out" / "fluid.0002.vdb").string());
    ASSERT_NO_THROW(file.open());
    openvdb::GridBase::Ptr base = file.readGrid("surface");
    file.close();
    auto surface = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
    ASSERT_TRUE(surface);
    EXPECT_EQ(surface->getGridClass(), openvdb::GRID_LEVEL_SET);
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> phi(*surface);
    const double c = side / 2;
    EXPECT_LT(phi.wsSample(openvdb::Vec3d(t + c, c, c)), 0.0);
    auto crossing = [&](double from, double to) {  // first sign change walking from `from` to `to`, m
        const int steps = 400;
        double prevX = from, prev = phi.wsSample(openvdb::Vec3d(from, c, c));
        for (int k = 1; k <= steps; ++k) {
            const double x = from + (to - from) * k / steps;
            const double v = phi.wsSample(openvdb::Vec3d(x, c, c));
            if ((prev < 0) != (v < 0)) return prevX + (x - prevX) * prev / (prev - v);
            prevX = x, prev = v;
        }
        return std::nan("");
    };
    const double right = crossing(t + c, t + side + 4 * r), left = crossing(t + c, t - 4 * r);
    std::printf("measured: |p| up to %.3g Pa; surface crossings at x = %.5f and %.5f m (faces %.3f, %.3f)\n",
                worstPressure, left, right, t, t + side);
    EXPECT_NEAR(right, t + side, r);
    EXPECT_NEAR(left, t, r);
    fs::remove_all(dir);
}

// A 2D block in free fall (no walls; nothing but gravity acts on it): after t every particle moves at g t
// exactly, up to the float columns, and the kinetic energy is ½ N m (g t)².
TEST(OutputContent, FreeFallingBlockGainsGravityTimesTimeInEveryParticle) {
    const double r = 0.005, t = 0.05;
    Json scene = freeBlock(2, r, 0.1, {0.0, 0.0}, t, 1 / t);
    scene["effects"]["gravity"] = {{"g", {0.0, -kG}}};
    const fs::path dir = freshDir("free_fall");
    const test::ProcessResult run = runScene(scene, dir);
    ASSERT_EQ(run.exitCode, 0) << run.output;
    const double m = test::buildFromJson(scene).simulation->particleMass();
    const PlyTable ply = readPly(dir / "out" / "particles.0002.ply");
    ASSERT_EQ(ply.rows, 100u);
    for (std::size_t i = 0; i < ply.rows; ++i) {
        // v = g t summed over ~20 float steps: round-off ~1e-7 m/s; g × 1.01 would be off by 5e-3.
        EXPECT_NEAR(ply.at(i, "vy"), -kG * t, 1e-5) << i;
        EXPECT_NEAR(ply.at(i, "vx"), 0.0, 1e-5) << i;
    }
    const Json sum = readJson(dir / "out" / "summary.json");
    const double ke = 0.5 * 100 * m * (kG * t) * (kG * t);
    EXPECT_NEAR(sum["kinetic_energy"].get<double>(), ke, 1e-5 * ke);
    fs::remove_all(dir);
}

// A 2D column 0.2 m deep (20 × 20 particles) at rest in a closed tank, 0.2 s after its start: the written
// density is ρ0 and the pressure grows as ρ0 g d with depth d.
TEST(OutputContent, RestingColumnWritesRestDensityAndHydrostaticPressure) {
    const double r = 0.005, depth = 0.2;
    Json s;
    s["name"] = "output_content_column";
    // The hydrostatic scenes' tolerances: with the default divergence tolerance (0.1 %) the divergence solve's
    // κ_v carries a varying share of the pressure and the written p (the density solve's κ ρ² / ρ0) swings by
    // ±25 % from frame to frame (measured); with these it stays within 5 % of ρ0 g d from 0.1 s on.
    s["simulation"] = {{"dimension", 2}, {"particle_radius", r}, {"end_time", 0.2}, {"fps", 5},
                       {"time_step", {{"max", 0.002}}},
                       {"pressure", {{"max_density_error_percent", 0.001}, {"max_divergence_error_percent", 0.01}}}};
    s["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {0.2, depth}}}});
    s["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {0.2, 0.3}}}});
    s["effects"]["gravity"] = {{"g", {0.0, -kG}}};
    s["effects"]["xsph"] = {{"epsilon", 0.1}};  // as the hydrostatic scenes: damps the start's ringing
    s["outputs"]["particles"] = {{"format", "ply"}};
    const fs::path dir = freshDir("column");
    const test::ProcessResult run = runScene(s, dir);
    ASSERT_EQ(run.exitCode, 0) << run.output;
    const PlyTable ply = readPly(dir / "out" / "particles.0002.ply");
    ASSERT_EQ(ply.rows, 20u * 20u);
    // Depth bands of 2 cm below the first kernel support under the surface (whose particles have a partial
    // support): mean pressure against ρ0 g d at the band's mean depth.
    std::map<int, std::pair<double, double>> bands;  // band -> (Σ p, Σ d)
    std::map<int, int> count;
    double densitySum = 0, worstSpeed = 0;
    std::size_t interior = 0;
    for (std::size_t i = 0; i < ply.rows; ++i) {
        const double d = depth - ply.at(i, "y");
        worstSpeed = std::max(worstSpeed, std::hypot(double(ply.at(i, "vx")), double(ply.at(i, "vy"))));
        if (d < 4 * r || ply.at(i, "x") < 4 * r || ply.at(i, "x") > 0.2 - 4 * r || ply.at(i, "y") < 4 * r) continue;
        ++interior;
        densitySum += ply.at(i, "density");
        const int band = int(d / 0.02);
        bands[band].first += ply.at(i, "pressure");
        bands[band].second += d;
        ++count[band];
    }
    // At rest: the start's ringing is damped to a few cm/s by 0.2 s (measured: 0.03 m/s) against √(g d) = 1.4 m/s.
    EXPECT_LT(worstSpeed, 0.1);
    ASSERT_GT(interior, 200u);
    // Mean interior density ρ0 within 0.01 %: ten times the solve's tolerance on the mean predicted error, the
    // written density being the one at the step's start (measured: +0.001 %).
    EXPECT_NEAR(densitySum / interior, kRho0, 1e-4 * kRho0);
    for (const auto& [band, sums] : bands) {
        const double p = sums.first / count[band], d = sums.second / count[band];
        // Uncorrected SPH is 2–11 % above ρ g d inside a settled column (docs/status.md, Known limits); the
        // hydrostatic tests allow 15 %, and so does this one (measured here at 0.2 s: 0.95–1.03).
        EXPECT_NEAR(p / (kRho0 * kG * d), 1.0, 0.15) << "band at depth " << d << " m: " << p << " Pa";
    }
    fs::remove_all(dir);
}

// A box on a kinematic path through a tank of water (CLI): bodies.csv has its documented columns, one row per
// frame, and the box's position and velocity at each frame time are the path's exactly.
TEST(OutputContent, KinematicBodyRowsInBodiesCsvAreItsPathAtTheFrameTimes) {
    Json s;
    s["name"] = "output_content_bodies";
    s["simulation"] = {{"dimension", 2}, {"particle_radius", 0.01}, {"end_time", 0.2}, {"fps", 10},
                       {"time_step", {{"max", 0.002}}}};
    s["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {1.0, 0.3}}}});
    s["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {1.0, 0.8}}}});
    s["effects"]["gravity"] = {{"g", {0.0, -kG}}};
    Json b = {{"name", "plough"}, {"shape", "box"}, {"type", "kinematic"}, {"position", {0.2, 0.2}}, {"size", {0.06, 0.2}}};
    b["path"] = Json::array({{{"time", 0.0}, {"position", {0.2, 0.2}}}, {{"time", 0.4}, {"position", {0.6, 0.2}}}});
    s["rigid_bodies"] = Json::array({b});
    s["outputs"]["bodies"] = Json::object();
    const fs::path dir = freshDir("bodies");
    const test::ProcessResult run = runScene(s, dir);
    ASSERT_EQ(run.exitCode, 0) << run.output;
    const Csv csv = parseCsv(readText(dir / "out" / "bodies.csv"));
    const std::vector<std::string> header = {
        "frame",    "time",     "name",     "type",     "com_x",    "com_y",    "com_z",    "origin_x", "origin_y",
        "origin_z", "qw",       "qx",       "qy",       "qz",       "vx",       "vy",       "vz",       "wx",
        "wy",       "wz",       "fluid_fx", "fluid_fy", "fluid_fz", "fluid_tx", "fluid_ty", "fluid_tz", "motor_torque"};
    EXPECT_EQ(csv.header, header);
    ASSERT_EQ(csv.rows.size(), 3u);  // t = 0, 0.1, 0.2
    for (std::size_t k = 0; k < 3; ++k) {
        EXPECT_EQ(csv.rows[k].size(), header.size());
        EXPECT_EQ(csv.rows[k][2], "plough");
        EXPECT_EQ(csv.rows[k][3], "kinematic");
        EXPECT_EQ(csv.number(k, "frame"), double(k + 1));
        EXPECT_NEAR(csv.number(k, "time"), 0.1 * k, 1e-9);
    }
    // On the path (0.2, 0.2) → (0.6, 0.2) over 0.4 s: x = 0.2 + t, v = (1, 0), no turn. Written with 9 digits.
    for (std::size_t k = 1; k < 3; ++k) {
        const double t = 0.1 * k;
        EXPECT_NEAR(csv.number(k, "com_x"), 0.2 + t, 1e-8) << "frame " << k + 1;
        EXPECT_NEAR(csv.number(k, "com_y"), 0.2, 1e-8);
        EXPECT_NEAR(csv.number(k, "origin_x"), 0.2 + t, 1e-8);
        EXPECT_NEAR(csv.number(k, "vx"), 1.0, 1e-8);
        EXPECT_NEAR(csv.number(k, "vy"), 0.0, 1e-8);
        EXPECT_NEAR(csv.number(k, "wz"), 0.0, 1e-12);
        EXPECT_NEAR(csv.number(k, "qw"), 1.0, 1e-12);
        // The plough pushes water ahead of it: the fluid's force on it points back (−x).
        EXPECT_LT(csv.number(k, "fluid_fx"), 0.0);
    }
    const Json sum = readJson(dir / "out" / "summary.json");
    EXPECT_EQ(sum["frames_written"].get<int>(), 3);
    // The 50 × 15 lattice less the points inside the plough.
    EXPECT_EQ(sum["fluid_particles"].get<std::size_t>() + sum["removed_inside_bodies"].get<std::size_t>(), 50u * 15u);
    EXPECT_GT(sum["removed_inside_bodies"].get<std::size_t>(), 0u);
    EXPECT_GT(sum["boundary_particles"].get<std::size_t>(), 0u);
    const Json frame3 = readJson(dir / "out" / "bodies.0003.json");
    EXPECT_NEAR(frame3["bodies"][0]["centre_of_mass"][0].get<double>(), 0.4, 1e-9);
    fs::remove_all(dir);
}

// The writers the run loop calls, on a micropolar tank stirred by a kinematic paddle, stepped here: each PLY
// column is the state it was written from (ω as wx wy wz, p = κ ρ² / ρ0), and each bodies.csv row's fluid force
// is the time average of the per-step forces over that frame's steps (Σ F Δt / Σ Δt), not one step more or less.
TEST(OutputContent, WrittenColumnsAreTheStateAndBodyForcesAreTheFrameAverage) {
    Json s;
    s["name"] = "output_content_writers";
    s["simulation"] = {{"dimension", 2}, {"particle_radius", 0.01}, {"time_step", {{"max", 0.002}}}};
    s["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {0.6, 0.3}}}});
    s["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {0.6, 0.6}}}});
    s["effects"]["gravity"] = {{"g", {0.0, -kG}}};
    s["effects"]["micropolar"] = {{"transfer", 0.05}, {"inertia", 0.01}, {"viscosity", 0.001}, {"mode", "paper"}};
    Json b = {{"name", "paddle"}, {"shape", "box"}, {"type", "kinematic"}, {"position", {0.15, 0.15}},
              {"size", {0.04, 0.16}}, {"velocity", {0.5, 0.0}}};
    s["rigid_bodies"] = Json::array({b});
    BuiltScene built = test::buildFromJson(s);
    Simulation& sim = *built.simulation;
    ASSERT_TRUE(built.rigid);
    const fs::path dir = freshDir("writers");
    BodyWriter writer(dir.string(), false);
    const double fps = 20;
    std::vector<Vec3d> expected;  // per frame: Σ F Δt / Σ Δt of its steps
    writer.writeFrame(*built.rigid, 1, 0.0);
    for (int frame = 2; frame <= 4; ++frame) {
        const double until = (frame - 1) / fps;
        Vec3d impulse = Vec3d::Zero();
        double span = 0;
        Vec3d firstStep = Vec3d::Zero();
        double firstDt = 0;
        while (sim.time() < until - 1e-9) {
            sim.step(until);
            if (span == 0) firstStep = built.rigid->states()[0].fluidForce, firstDt = sim.dt();
            impulse += built.rigid->states()[0].fluidForce * sim.dt();
            span += sim.dt();
        }
        expected.push_back(impulse / span);
        std::printf("measured: frame %d: mean fluid force (%.6g, %.6g) N/m; without its first step it would move by "
                    "%.2g of it\n", frame, (impulse / span).x(), (impulse / span).y(),
                    ((impulse - firstStep * firstDt) / (span - firstDt) - impulse / span).norm() / (impulse / span).norm());
        writer.writeFrame(*built.rigid, frame, sim.time());
    }
    const Csv csv = parseCsv(writer.csv());
    ASSERT_EQ(csv.rows.size(), 4u);
    for (std::size_t k = 1; k < 4; ++k) {
        const Vec3d f = expected[k - 1];
        ASSERT_GT(f.norm(), 1.0) << "the paddle feels the water";
        // 9 significant digits in the CSV: 1e-7 of the force leaves margin; leaving the frame's first step out of
        // the average would move it by 4–23 % of itself (measured, printed above).
        EXPECT_NEAR(csv.number(k, "fluid_fx"), f.x(), 1e-7 * f.norm()) << "frame " << k + 1;
        EXPECT_NEAR(csv.number(k, "fluid_fy"), f.y(), 1e-7 * f.norm()) << "frame " << k + 1;
    }

    // The particle columns: the base ones, then ω; each the state's value as a float.
    const PlyTable ply = parsePly(encodeParticlesPly(sim), dir / "frame.ply");
    std::vector<std::string> names = kBaseColumns;
    names.insert(names.end(), {"wx", "wy", "wz"});
    EXPECT_EQ(ply.names, names);
    ASSERT_EQ(ply.rows, sim.fluid().size());
    const auto& x = sim.fluid().get<Vec3>("x");
    const auto& v = sim.fluid().get<Vec3>("v");
    const auto& rho = sim.fluid().get<Real>("density");
    const auto& kappa = sim.pressureSolver().densityStiffness();
    const auto& w = sim.fluid().get<Vec3>("micropolar.omega");
    double spin = 0;
    for (std::size_t i = 0; i < ply.rows; ++i) {
        for (int a = 0; a < 3; ++a) {
            EXPECT_EQ(ply.at(i, std::string(1, "xyz"[a])), float(x[i][a]));
            EXPECT_EQ(ply.at(i, std::string("v") + "xyz"[a]), float(v[i][a]));
            EXPECT_EQ(ply.at(i, std::string("w") + "xyz"[a]), float(w[i][a]));
        }
        EXPECT_EQ(ply.at(i, "density"), float(rho[i]));
        EXPECT_FLOAT_EQ(ply.at(i, "pressure"), float(double(kappa[i]) * rho[i] * rho[i] / kRho0));
        spin = std::max(spin, double(std::abs(w[i].z())));
    }
    EXPECT_GT(spin, 0.1) << "the paddle spins the fluid up: the ω columns carry it";  // measured: several 1/s
    fs::remove_all(dir);
}
