// Probes (app/output/probes.h) read what an engineer's instruments would, in a state whose answer is known: a
// 2D water column at rest (../shared/reference/README.md, section 2): p = ρ g d at depth d, the floor carries
// the weight of the water, the free surface stands at the filled height H. And they only observe: a run with
// probes steps exactly as one without, samples at its own rate, and a resumed run writes the same rows.
#include "cli_process.h"
#include "test_util.h"

#include "app/output/probes.h"
#include "fluid/checksum.h"
#include "fluid/effects/wall_loads.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace swirl;

namespace {

constexpr double kG = 9.81, kH = 0.5, kWidth = 0.6;  // hydrostatic_2d: the column fills 0.6 × 0.5 m
constexpr double kSettle = 2.0, kAverageFrom = 1.75;   // s: the probes are averaged over the last 0.25 s
constexpr double kDepths[3] = {0.10, 0.25, 0.40};      // m: the point probes' depths (probes 0–2, then 6 on)

Json hydrostaticColumn() { return Json::parse(std::ifstream(test::sourcePath("assets/scenes/hydrostatic_2d.json"))); }

Json columnWithProbes() {
    Json scene = hydrostaticColumn();
    scene["outputs"]["probes"] = {
        {"plot", false},
        {"pressure", {{"rate", 100}, {"points", Json::array({
            {{"name", "d0.10"}, {"position", {0.3, kH - 0.10}}},
            {{"name", "d0.25"}, {"position", {0.3, kH - 0.25}}},
            {{"name", "d0.40"}, {"position", {0.3, kH - 0.40}}},
            {{"name", "floor"}, {"position", {0.3, 0.0}}, {"normal", {0, 1}}, {"size", 0.02}},
            {{"name", "side_wall"}, {"position", {0.0, 0.1}}, {"normal", {1, 0}}, {"size", 0.02}},
            {{"name", "air"}, {"position", {0.3, 0.7}}},
        })}}},
        {"gauges", {{"rate", 100}, {"lines", Json::array({
            {{"name", "mid"}, {"position", {0.3, 0.0}}, {"height", 0.8}},
            {{"name", "near_wall"}, {"position", {0.05, 0.0}}, {"height", 0.8}},
        })}}},
        {"forces", {{"rate", 100}, {"regions", Json::array({
            {{"name", "floor_load"}, {"min", {-0.1, -0.1}}, {"max", {0.7, 0.002}}, {"moment_point", {0.3, 0.0}}},
        })}}},
    };
    // Four more points at each depth of the first three, across the width (all ≥ 20 r from the side walls): the
    // settled packing's κ differs from particle to particle and the pattern freezes at rest, so one point reads
    // its neighbourhood's share of it; five points across the column average it out.
    for (double d : kDepths)
        for (double x : {0.1, 0.2, 0.4, 0.5})
            scene["outputs"]["probes"]["pressure"]["points"].push_back(
                {{"name", "d" + std::to_string(d).substr(0, 4) + "_x" + std::to_string(x).substr(0, 3)}, {"position", {x, kH - d}}});
    return scene;
}

struct SettledColumn {
    BuiltScene scene;
    std::unique_ptr<ProbeWriter> probes;
    std::vector<double> meanPressure, meanGauge;  // over the samples after kAverageFrom
    RegionLoad floor;                             // at the last step
};

// The column after kSettle seconds, built once for the tests below.
const SettledColumn& settled() {
    static SettledColumn c = [] {
        SettledColumn s{test::buildFromJson(columnWithProbes()), nullptr, {}, {}, {}};
        Simulation& sim = *s.scene.simulation;
        s.probes = std::make_unique<ProbeWriter>(test::scratchPath("probes").string(), s.scene.probes, sim);
        s.meanPressure.assign(s.scene.probes.pressure.size(), 0.0);
        s.meanGauge.assign(s.scene.probes.gauges.size(), 0.0);
        int samples = 0;
        while (sim.time() < kSettle) {
            const double t0 = sim.time();
            sim.step(kSettle);
            s.probes->afterStep(sim, t0);
            if (t0 < kAverageFrom || !SampleClock{100}.dueAtEndOf(t0, sim.time())) continue;
            for (std::size_t k = 0; k < s.meanPressure.size(); ++k) s.meanPressure[k] += s.probes->lastPressures()[k];
            for (std::size_t k = 0; k < s.meanGauge.size(); ++k) s.meanGauge[k] += s.probes->lastGaugeHeights()[k];
            ++samples;
        }
        for (double& p : s.meanPressure) p /= samples;
        for (double& h : s.meanGauge) h /= samples;
        s.floor = sim.findEffect<const WallLoads>()->loads().at(0);
        return s;
    }();
    return c;
}

std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream ss(text);
    for (std::string l; std::getline(ss, l);) out.push_back(l);
    return out;
}

}  // namespace

// Issue 21's 2 %, at every depth, for the mean of five points across the column (points in the fluid: the
// Shepard interpolation of the particles' κ ρ²/ρ0, extrapolated hydrostatically), and 10 % for each point. One
// point reads the frozen pattern of the settled packing's κ around it, which rounding changes: single points
// read −3.8 to +2.9 % in the Release build with AVX-512 and −5.9 to +3.6 % in an AVX2 build, the means of five
// −1.51 to +0.82 % and −1.50 to +0.45 % (2026-12-24). On the walls (wall sensors: the wall load over the face):
// −0.04 % on the floor and −0.54 % on the side wall at d = 0.4 m (AVX2: −0.52 % and −0.01 %). Not tested
// because it is known not to hold: a point probe within one kernel support (4r) of a wall reads the rows next to
// it, whose κ balances Akinci's single-κ wall term (+41 % at r above the floor); wall pressure is what the wall
// sensor is for (docs/outputs.md, "Probes").
TEST(Probes, PressureInAColumnAtRestIsRhoGTimesDepthWithinTwoPercent) {
    const SettledColumn& c = settled();
    const double rho0 = c.scene.simulation->restDensity();
    const auto& probes = c.scene.probes.pressure;
    for (int k = 0; k < 3; ++k) {
        const double expected = rho0 * kG * kDepths[k];
        double mean = c.meanPressure[std::size_t(k)];
        std::printf("  d%.2f: %+.2f %%", kDepths[k], 100 * (c.meanPressure[std::size_t(k)] / expected - 1));
        for (std::size_t q = 6 + 4 * std::size_t(k); q < 10 + 4 * std::size_t(k); ++q) {
            std::printf(" %+.2f %%", 100 * (c.meanPressure[q] / expected - 1));
            EXPECT_NEAR(c.meanPressure[q] / expected, 1.0, 0.10) << probes[q].name;
            mean += c.meanPressure[q];
        }
        mean /= 5;
        std::printf("; mean of the five %+.2f %%\n", 100 * (mean / expected - 1));
        EXPECT_NEAR(c.meanPressure[std::size_t(k)] / expected, 1.0, 0.10) << probes[std::size_t(k)].name;
        EXPECT_NEAR(mean / expected, 1.0, 0.02) << "mean of the five points at d = " << kDepths[k];
    }
    for (std::size_t k = 3; k < 5; ++k) {
        const double depth = k == 3 ? kH : kH - 0.1, expected = rho0 * kG * depth, p = c.meanPressure[k];
        std::printf("  %-9s p = %8.1f Pa, ρ g d = %8.1f Pa (%+.2f %%)\n", probes[k].name.c_str(), p, expected,
                    100 * (p / expected - 1));
        EXPECT_NEAR(p / expected, 1.0, 0.02) << probes[k].name;
    }
}

TEST(Probes, PressureProbeInTheAirReadsZero) { EXPECT_EQ(settled().meanPressure[5], 0.0); }

// The ½ crossing of the kernel sum sits half a particle radius below the filled height (measured −0.54 r in the
// middle, −0.50 r at 0.05 m from the side wall): the settled packing's surface row, not a bias of the gauge
// large against any wave it is meant for (r = 5 mm here). Allowed: 0.75 r.
TEST(Probes, WaveGaugeReadsTheFilledHeightOfAPoolAtRestWithinThreeQuartersOfARadius) {
    const SettledColumn& c = settled();
    const double r = c.scene.simulation->settings().particleRadius;
    for (std::size_t k = 0; k < c.meanGauge.size(); ++k) {
        std::printf("  %-9s h = %.5f m (H = %.3f m, %+.2f r)\n", c.scene.probes.gauges[k].name.c_str(), c.meanGauge[k],
                    kH, (c.meanGauge[k] - kH) / r);
        EXPECT_NEAR(c.meanGauge[k], kH, 0.75 * r) << c.scene.probes.gauges[k].name;
    }
}

// Spray above the water (a 4 × 4 particle blob 0.3 m above a 0.2 m pool, on the gauge's line): the default
// "contiguous" gauge reads the pool standing on its foot, "highest" the blob's top (at 0.54 m, within a radius).
TEST(Probes, ContiguousGaugeReadsThePoolUnderSprayAndHighestReadsTheSpray) {
    Json scene = hydrostaticColumn();
    scene["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {0.6, 0.2}}},
                                             {{"min", {0.28, 0.5}}, {"max", {0.32, 0.54}}}});
    scene["outputs"]["probes"] = {{"plot", false}, {"gauges", {{"rate", 1000}, {"lines", Json::array({
        {{"name", "contiguous"}, {"position", {0.3, 0.0}}, {"height", 0.8}},
        {{"name", "highest"}, {"position", {0.3, 0.0}}, {"height", 0.8}, {"reading", "highest"}},
    })}}}};
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    ProbeWriter probes(test::scratchPath("probes_spray").string(), s.probes, sim);
    const double t0 = sim.time();
    sim.step(0.001);
    probes.afterStep(sim, t0);
    const double r = sim.settings().particleRadius;
    const auto& h = probes.lastGaugeHeights();
    std::printf("  contiguous %.4f m, highest %.4f m\n", h[0], h[1]);
    EXPECT_NEAR(h[0], 0.2, 0.75 * r);
    EXPECT_NEAR(h[1], 0.54, r);
}

// Σ F over the floor's samples is the weight of the water (the side walls are vertical and take none of it):
// measured +0.32 % (the column's residual motion); allowed 0.5 %. The moment about the floor's centre vanishes by
// symmetry: allowed 0.1 % of the weight times the half width (measured 0.04 %).
TEST(Probes, FloorForceProbeCarriesTheWeightOfTheWaterWithinHalfAPercent) {
    const SettledColumn& c = settled();
    const Simulation& sim = *c.scene.simulation;
    const double weight = sim.particleMass() * double(sim.fluid().size()) * kG;
    std::printf("  floor F = (%.2f, %.2f) N/m, weight %.2f N/m (%+.3f %%), moment %.3f N m/m, %d samples\n",
                c.floor.force.x(), c.floor.force.y(), weight, 100 * (-c.floor.force.y() / weight - 1), c.floor.moment.z(),
                c.floor.samples);
    EXPECT_NEAR(-c.floor.force.y() / weight, 1.0, 0.005);
    EXPECT_LT(std::abs(c.floor.force.x()), 0.001 * weight);
    // The settled packing's asymmetry: measured −0.14e-3 / 0.34e-3 / 1.48e-3 of weight × half-width in the
    // AVX-512, AVX2 and portable builds.
    EXPECT_LT(std::abs(c.floor.moment.z()), 0.003 * weight * kWidth / 2);
    EXPECT_EQ(c.floor.samples, int(std::lround(kWidth / sim.settings().spacing())) + 3);  // the floor row and the corners
}

// Probes observe: the force probes' effect reads the solves' terms and writes nothing the step uses.
TEST(Probes, ARunWithProbesStepsBitForBitAsOneWithout) {
    BuiltScene with = test::buildFromJson(columnWithProbes()), without = test::buildFromJson(hydrostaticColumn());
    ProbeWriter probes(test::scratchPath("probes_observe").string(), with.probes, *with.simulation);
    for (int i = 0; i < 40; ++i) {
        const double t0 = with.simulation->time();
        with.simulation->step();
        probes.afterStep(*with.simulation, t0);
        without.simulation->step();
    }
    EXPECT_EQ(stateChecksum(*with.simulation), stateChecksum(*without.simulation));
}

// The CLI writes each set's CSV at its own rate with units in the header, and a resumed run rewrites the rows
// after its checkpoint byte for byte (same binary, one thread).
TEST(Probes, CliWritesEachSetAtItsRateWithUnitsAndAResumeRewritesTheSameRows) {
    const fs::path work = test::scratchPath("probes_cli");
    fs::remove_all(work);
    fs::create_directories(work);
    const fs::path straight = work / "straight", copy = work / "copy";
    const test::ProcessResult run = test::runSwirl(
        {"run", test::sourcePath("assets/scenes/buchner_dam_break_2d.json"), "--set", "simulation.particle_radius=0.01",
         "--set", "outputs.probes.plot=false", "--end-time", "0.1", "--checkpoint-every", "20", "--threads", "1",
         "--quiet", "--out", straight.string()},
        work / "run.txt");
    ASSERT_EQ(run.exitCode, 0) << run.output;
    const auto pressure = lines(test::readFile(straight / "probes_pressure.csv"));
    const auto gauges = lines(test::readFile(straight / "probes_gauges.csv"));
    const auto forces = lines(test::readFile(straight / "probes_forces.csv"));
    ASSERT_FALSE(pressure.empty());
    EXPECT_EQ(pressure[0], "time_s,P1_Pa,P1_upper_Pa");
    EXPECT_EQ(gauges[0], "time_s,H_x0.3_m,H_far_wall_m");
    EXPECT_EQ(forces[0], "time_s,far_wall_Fx_N_per_m,far_wall_Fy_N_per_m,far_wall_Mz_Nm_per_m");
    EXPECT_EQ(pressure.size(), 1u + 100u);  // 1000 /s over 0.1 s
    EXPECT_EQ(gauges.size(), 1u + 10u);     // 100 /s
    EXPECT_EQ(forces.size(), 1u + 100u);    // 1000 /s

    std::vector<std::string> checkpoints;
    for (const std::string& n : test::listDirectory(straight))
        if (n.rfind("checkpoint.", 0) == 0) checkpoints.push_back(n);
    std::sort(checkpoints.begin(), checkpoints.end());
    ASSERT_EQ(checkpoints.size(), 2u);
    fs::copy(straight, copy, fs::copy_options::recursive);
    // A run cut off after the older checkpoint: the last row of each set is missing.
    for (const char* set : {"probes_pressure.csv", "probes_gauges.csv", "probes_forces.csv"}) {
        const std::string text = test::readFile(straight / set);
        std::ofstream(copy / set, std::ios::binary | std::ios::trunc) << text.substr(0, text.rfind('\n', text.size() - 2) + 1);
    }
    const test::ProcessResult resumed =
        test::runSwirl({"resume", (copy / checkpoints.front()).string(), "--quiet"}, work / "resume.txt");
    ASSERT_EQ(resumed.exitCode, 0) << resumed.output;
    for (const char* set : {"probes_pressure.csv", "probes_gauges.csv", "probes_forces.csv"})
        EXPECT_EQ(test::readFile(copy / set), test::readFile(straight / set)) << set;
    fs::remove_all(work);
}

// The same in 3D (hydrostatic_3d: a 0.3 m cube of water, 15 particles deep at r = 1 cm): five points at mid-depth,
// which all read low alike (−1.74 to −2.22 %, mean −1.98 %, in the AVX-512 build; the centre −2.19 % in a portable
// one): at 15 particles deep the column's pressure is 2 % short of ρ g d, not the packing's noise as in 2D, so
// their mean is allowed 3 % and each point 10 %; a 6 × 6 cm floor sensor, measured −1.01 % (allowed 2 %); and the
// floor's load,
// measured +3.6 % of the weight: the side walls' Akinci samples push along the wall where κ grows with depth,
// so the four walls hold the water down by a few per cent of its weight, an error of first order in r
// (+5.7 / +3.6 / +2.9 % at r = 15 / 10 / 7.5 mm; in 2D, 100 particles deep beside two walls, +0.3 %).
// Allowed 5 %.
TEST(Probes, ThreeDimensionalColumnReadsRhoGDepthOnASquareSensorAndItsWeightOnTheFloor) {
    Json scene = Json::parse(std::ifstream(test::sourcePath("assets/scenes/hydrostatic_3d.json")));
    scene["outputs"]["probes"] = {
        {"plot", false},
        {"pressure", {{"rate", 100}, {"points", Json::array({
            {{"name", "mid"}, {"position", {0.15, 0.15, 0.15}}},
            {{"name", "floor"}, {"position", {0.15, 0.0, 0.15}}, {"normal", {0, 1, 0}}, {"size", 0.06}},
            {{"name", "mid_x-"}, {"position", {0.09, 0.15, 0.15}}},
            {{"name", "mid_x+"}, {"position", {0.21, 0.15, 0.15}}},
            {{"name", "mid_z-"}, {"position", {0.15, 0.15, 0.09}}},
            {{"name", "mid_z+"}, {"position", {0.15, 0.15, 0.21}}},
        })}}},
        {"forces", {{"rate", 100}, {"regions", Json::array({
            {{"name", "floor_load"}, {"min", {-0.1, -0.1, -0.1}}, {"max", {0.4, 0.004, 0.4}}, {"moment_point", {0.15, 0.0, 0.15}}},
        })}}},
    };
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    ProbeWriter probes(test::scratchPath("probes3d").string(), s.probes, sim);
    std::vector<double> mean(6, 0.0);
    RegionLoad meanLoad;
    int samples = 0;
    while (sim.time() < kSettle) {
        const double t0 = sim.time();
        sim.step(kSettle);
        probes.afterStep(sim, t0);
        if (t0 < kAverageFrom || !SampleClock{100}.dueAtEndOf(t0, sim.time())) continue;
        for (int k = 0; k < 6; ++k) mean[k] += probes.lastPressures()[k];
        meanLoad.force += sim.findEffect<const WallLoads>()->loads().at(0).force;
        meanLoad.moment += sim.findEffect<const WallLoads>()->loads().at(0).moment;
        ++samples;
    }
    const double rho0 = sim.restDensity(), column = 0.3;
    const double expected[] = {rho0 * kG * column / 2, rho0 * kG * column};
    double midMean = 0;
    for (int k = 0; k < 6; ++k) {
        mean[k] /= samples;
        const double e = expected[k == 1 ? 1 : 0];
        std::printf("  %-6s p = %8.1f Pa, ρ g d = %8.1f Pa (%+.2f %%)\n", s.probes.pressure[k].name.c_str(), mean[k],
                    e, 100 * (mean[k] / e - 1));
        EXPECT_NEAR(mean[k] / e, 1.0, k == 1 ? 0.02 : 0.10) << s.probes.pressure[k].name;
        if (k != 1) midMean += mean[k] / 5;
    }
    std::printf("  mid-depth, mean of the five points: %+.2f %%\n", 100 * (midMean / expected[0] - 1));
    EXPECT_NEAR(midMean / expected[0], 1.0, 0.03);
    RegionLoad floor = meanLoad;
    floor.force /= samples;
    floor.moment /= samples;
    const double weight = sim.particleMass() * double(sim.fluid().size()) * kG;
    std::printf("  floor F = (%.3f, %.2f, %.3f) N, weight %.2f N (%+.3f %%), moment (%.4f, %.4f, %.4f) N m\n",
                floor.force.x(), floor.force.y(), floor.force.z(), weight, 100 * (-floor.force.y() / weight - 1),
                floor.moment.x(), floor.moment.y(), floor.moment.z());
    EXPECT_NEAR(-floor.force.y() / weight, 1.0, 0.05);
    EXPECT_LT(floor.moment.norm(), 0.001 * weight * column / 2);
}

namespace {

// A 2D tank L × h whose left half starts 2a higher than its right: mostly the first sloshing mode
// η(x, t) ∝ cos(π x / L) cos(ω1 t), plus the odd higher ones (a step's cosine series), with
// ω1² = g k tanh(k h), k = π / L (linear theory, e.g. Ibrahim 2005, "Liquid sloshing dynamics", eq. 1.23).
constexpr double kTankL = 1.0, kDepth = 0.4, kStep = 0.02;

Json sloshingTank(int gauges) {
    const double r = 0.005;
    Json lines = Json::array();
    for (int g = 0; g < gauges; ++g)
        lines.push_back({{"name", "g" + std::to_string(g)}, {"position", {(g + 0.5) * kTankL / gauges, 0.0}}, {"height", 0.7}});
    return {
        {"name", "sloshing"},
        {"simulation", {{"dimension", 2}, {"particle_radius", r}, {"end_time", 5.0}, {"fps", 10},
                        {"time_step", {{"cfl", 1.0}, {"max", 0.002}}}}},
        {"fluid", {{"density", 1000}, {"blocks", Json::array({
            {{"min", {0.0, 0.0}}, {"max", {kTankL / 2, kDepth + kStep}}},
            {{"min", {kTankL / 2, 0.0}}, {"max", {kTankL, kDepth - kStep}}},
        })}}},
        {"boundaries", Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {kTankL, 0.8}}, {"inside", true}}})},
        {"effects", {{"gravity", {{"g", {0, -9.81}}}}, {"xsph", {{"epsilon", 0.01}}}}},
        {"outputs", {{"probes", {{"plot", false}, {"gauges", {{"rate", 100}, {"lines", lines}}}}}}},
    };
}

}  // namespace

// The first mode's amplitude A1(t) = (2/N) Σ_g η_g cos(π x_g / L) over N gauges across the tank (the discrete
// cosine projection, which removes the symmetric modes and the odd ones up to the 2N−1-th) crosses zero every
// half period; its mean period over 5 s is compared with T1 = 2π/ω1 = 1.2275 s. Measured −2.50 % at r = 5 mm,
// and −2.06 / −1.80 % at r = 10 / 2.5 mm (−3.07 % at half the amplitude): a period about 2 % short that does not
// shrink with resolution, which we have not explained (candidates: the Akinci walls' effective position, which
// shortens L, and the free surface half a radius below the filled height; a 2 % shorter L gives −1.4 %).
// Allowed 3.5 %.
TEST(Probes, SloshingTankGaugesOscillateAtTheAnalyticFirstModeWithinThreeAndAHalfPercent) {
    constexpr int kGauges = 20;
    BuiltScene s = test::buildFromJson(sloshingTank(kGauges));
    Simulation& sim = *s.simulation;
    ProbeWriter probes(test::scratchPath("sloshing").string(), s.probes, sim);
    std::vector<double> t, a1;
    while (sim.time() < 5.0) {
        const double t0 = sim.time();
        sim.step(5.0);
        probes.afterStep(sim, t0);
        if (!SampleClock{100}.dueAtEndOf(t0, sim.time())) continue;
        double a = 0;
        for (int g = 0; g < kGauges; ++g)
            a += probes.lastGaugeHeights()[g] * std::cos(M_PI * (g + 0.5) / kGauges);
        t.push_back(sim.time());
        a1.push_back(2 * a / kGauges);
    }
    const double k = M_PI / kTankL, omega1 = std::sqrt(9.81 * k * std::tanh(k * kDepth));
    const double expected = 2 * M_PI / omega1;
    // Zero crossings of A1 after the first period (while the released step breaks, A1 jitters about 0),
    // each counted once A1 has gone on to 30 % of its initial amplitude with the new sign (hysteresis).
    std::vector<double> crossings;
    const double threshold = 0.3 * std::abs(a1.front());
    double lastZero = 0;
    int sign = a1.front() > 0 ? 1 : -1;
    for (std::size_t i = 1; i < a1.size(); ++i) {
        if ((a1[i - 1] > 0) != (a1[i] > 0)) lastZero = t[i - 1] + (t[i] - t[i - 1]) * a1[i - 1] / (a1[i - 1] - a1[i]);
        if (sign * a1[i] < -threshold) {
            sign = -sign;
            if (lastZero > expected) crossings.push_back(lastZero);
        }
    }
    ASSERT_GE(crossings.size(), 5u) << "the tank must slosh for two periods after the first half";
    const double period = 2 * (crossings.back() - crossings.front()) / double(crossings.size() - 1);
    std::printf("  first mode: %zu zero crossings, period %.4f s, analytic %.4f s (%+.2f %%), A1(0) = %.4f m\n",
                crossings.size(), period, expected, 100 * (period / expected - 1), a1.front());
    EXPECT_NEAR(period / expected, 1.0, 0.035);
}
