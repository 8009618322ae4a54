// Run-time guards (fluid/step_guard.h) on a small built scene with injected faults, and from the CLI on a
// scene engineered to blow up: the run must stop with the guard's message, diagnostic.ply and the frames
// written before.
#include "app/output/ply_writer.h"
#include "app/analysis/sampling.h"
#include "cli_process.h"
#include "fluid/step_guard.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <limits>

namespace fs = std::filesystem;
using namespace swirl;

namespace {

// 81 particles in a closed 2D tank (tests/data/bad/valid_small_2d.json), not stepped.
BuiltScene smallTank(const std::vector<std::string>& overrides = {}) {
    return test::buildShipped("tests/data/bad/valid_small_2d.json", overrides);
}

}  // namespace

TEST(StepGuard, AQuietSceneRaisesNothing) {
    BuiltScene s = smallTank();
    EXPECT_TRUE(s.closedDomain);
    StepGuard guard;
    for (int k = 0; k < 5; ++k) {
        s.simulation->step();
        EXPECT_FALSE(guard.check(*s.simulation)) << "step " << k;
    }
    EXPECT_EQ(guard.outsideMax(), 0u);
}

TEST(StepGuard, NamesTheFirstParticleWithANonFiniteVelocity) {
    BuiltScene s = smallTank();
    s.simulation->fluid().get<Vec3>("v")[7][1] = std::numeric_limits<Real>::quiet_NaN();
    s.simulation->fluid().get<Vec3>("v")[20][0] = std::numeric_limits<Real>::infinity();
    StepGuard guard;
    const GuardViolation g = guard.check(*s.simulation);
    ASSERT_EQ(g.kind, GuardKind::NonFinite);
    EXPECT_EQ(g.particle, 7u);
    EXPECT_EQ(g.offenders, (std::vector<std::size_t>{7, 20}));
    EXPECT_NE(g.quantity.find("velocity is not finite (2 particles)"), std::string::npos) << g.quantity;
}

TEST(StepGuard, ALeakFromAClosedTankStopsAndOutflowFromAnOpenOneIsCounted) {
    BuiltScene s = smallTank();
    const Aabb dom = s.simulation->settings().domain;
    s.simulation->fluid().get<Vec3>("x")[3] = Vec3(Real(dom.max[0] + 0.1), 0.1f, 0);
    StepGuard closed;
    const GuardViolation g = closed.check(*s.simulation);
    ASSERT_EQ(g.kind, GuardKind::LeftDomain);  // 1 of 81 particles is above the 0.1 % share
    EXPECT_EQ(g.particle, 3u);
    EXPECT_NE(g.quantity.find("1 of 81 fluid particles are outside the domain"), std::string::npos) << g.quantity;

    StepGuardSettings open;
    open.closedDomain = false;
    StepGuard counting(open);
    EXPECT_FALSE(counting.check(*s.simulation));
    EXPECT_TRUE(counting.firstLeftThisStep());
    EXPECT_EQ(counting.firstLeaver(), 3u);
    EXPECT_EQ(counting.outsideNow(), 1u);
    EXPECT_FALSE(counting.check(*s.simulation));
    EXPECT_FALSE(counting.firstLeftThisStep());  // the note is printed once
    EXPECT_EQ(counting.outsideMax(), 1u);
}

TEST(StepGuard, AnOpenTopTankIsAnOpenDomain) {
    EXPECT_FALSE(smallTank({"boundaries[0].open_top=true"}).closedDomain);
}

TEST(StepGuard, DensityBlowUpMustPersistBeforeItStops) {
    BuiltScene s = smallTank();
    s.simulation->fluid().get<Real>("density")[5] = Real(2 * s.simulation->settings().restDensity);  // +100 %
    StepGuard guard;
    for (int k = 1; k < guard.settings().compressionSteps; ++k) EXPECT_FALSE(guard.check(*s.simulation)) << k;
    const GuardViolation g = guard.check(*s.simulation);
    ASSERT_EQ(g.kind, GuardKind::DensityBlowUp);
    EXPECT_EQ(g.particle, 5u);
    EXPECT_NE(g.quantity.find("(ρ − ρ0)/ρ0 = 100.0 %"), std::string::npos) << g.quantity;
}

TEST(StepGuard, ATimeStepPinnedAtItsMinimumStopsAfterManySteps) {
    BuiltScene s = smallTank();
    // CFL step 0.4 · 2r / |v| = 0.4 · 0.04 / 1e4 = 1.6 µs, below the default minimum of 10 µs.
    s.simulation->fluid().get<Vec3>("v")[11] = Vec3(1e4f, 0, 0);
    StepGuard guard;
    for (int k = 1; k < guard.settings().minStepSteps; ++k) ASSERT_FALSE(guard.check(*s.simulation)) << k;
    const GuardViolation g = guard.check(*s.simulation);
    ASSERT_EQ(g.kind, GuardKind::TimeStepCollapse);
    EXPECT_EQ(g.particle, 11u);
}

TEST(StepGuard, TheDiagnosticListsOffendersFirstThenTheirNeighborsOnce) {
    BuiltScene s = smallTank();
    s.simulation->step();  // the neighbor lists come from the step's search
    const std::vector<std::size_t> p = withNeighbors(*s.simulation, {40, 41});
    ASSERT_GT(p.size(), 2u);
    EXPECT_EQ(p[0], 40u);
    EXPECT_EQ(p[1], 41u);
    std::vector<std::size_t> sorted = p;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end()) << "a particle is listed twice";
}

TEST(RunGuardCli, AnEngineeredBlowUpStopsWithTheGuardsMessageADiagnosticAndTheEarlierFrames) {
    const fs::path work = test::scratchPath("guard_blow_up");
    fs::remove_all(work);
    fs::create_directories(work);
    const fs::path out = work / "out";
    const test::ProcessResult r = test::runSwirl(
        {"run", test::sourcePath("tests/data/guards/blow_up_min_step.json"), "--out", out.string(), "--quiet"},
        work / "output.txt");
    // Exit 5: a guard stopped the run (3 is kept for NaN/Inf).
    EXPECT_EQ(r.exitCode, 5) << r.output;
    EXPECT_NE(r.output.find("error: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(" at step "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(", t = "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(" s: fluid particle "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("wrote " + (out / "diagnostic.ply").string()), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("frames written so far are kept in"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("fluid left the closed domain at step 6"), std::string::npos) << r.output;  // a leak first

    const ParticleData d = readParticlesPly((out / "diagnostic.ply").string());
    EXPECT_GT(d.x.size(), 0u);
    // The frames before the stop are complete files.
    ASSERT_TRUE(fs::exists(out / "particles.0001.ply"));
    EXPECT_EQ(readParticlesPly((out / "particles.0001.ply").string()).x.size(), 300u);  // 15 × 20 lattice
    for (const std::string& name : test::listDirectory(out)) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
    if (!HasFailure()) fs::remove_all(work);
}

TEST(RunGuardCli, AFastFreeBlockCountsItsOutflowAndStopsWhenTheTimeStepIsPinnedAtItsMinimum) {
    const fs::path work = test::scratchPath("guard_time_step");
    fs::remove_all(work);
    fs::create_directories(work);
    const fs::path out = work / "out";
    const test::ProcessResult r = test::runSwirl(
        {"run", test::sourcePath("tests/data/guards/time_step_pinned.json"), "--out", out.string()}, work / "output.txt");
    EXPECT_EQ(r.exitCode, 5) << r.output;
    // Outflow from an open domain is a note, not an error.
    EXPECT_NE(r.output.find("swirl: note: step 1, t = 0.001 s: fluid particle "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("left the open domain"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("error: time step collapsed to its minimum at step 50, t = 0.0495 s: fluid particle "),
              std::string::npos) << r.output;
    EXPECT_NE(r.output.find("speed |v| = 100 m/s asks for a CFL step of 8e-05 s, below the minimum 0.001 s, for 50 "
                            "steps in a row; the fluid moves too fast for simulation.time_step.min = 0.001 s"),
              std::string::npos) << r.output;
    const ParticleData d = readParticlesPly((out / "diagnostic.ply").string());
    EXPECT_GE(d.x.size(), 1u);
    for (int f = 1; f <= 5; ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "particles.%04d.ply", f);
        EXPECT_TRUE(fs::exists(out / name)) << name;
    }
    if (!HasFailure()) fs::remove_all(work);
}

// The speed guard is for a fluid that runs away, not for spray: a particle with no neighbor at all moves
// ballistically and exerts no force, so it cannot feed an instability however fast it was thrown (shipped
// scenes had single particles squeezed out at 9–36 m/s). The same speed on a particle inside the fluid stops
// the run after speedSteps checks.
TEST(StepGuard, ASpeedBlowUpCountsParticlesWithNeighborsAndNotLoneSpray) {
    const Json scene = {
        // No re-sorting, so that particle k keeps its index through the step.
        {"simulation", {{"dimension", 2}, {"particle_radius", 0.02}, {"end_time", 0.1}, {"fps", 20}, {"sort_every", 0}}},
        {"fluid", {{"blocks", {{{"min", {0, 0}}, {"max", {0.36, 0.36}}}}}}},
        {"boundaries", {{{"shape", "box"}, {"min", {0, 0}}, {"max", {1, 1}}, {"inside", true}}}},
        {"effects", {{"gravity", {{"g", {0, -9.81}}}}}}};
    StepGuardSettings limits;
    limits.maxSpeed = 5;
    limits.speedSteps = 3;
    for (const bool lone : {true, false}) {
        BuiltScene s = test::buildFromJson(scene);
        Simulation& sim = *s.simulation;
        const std::size_t k = 40;  // inside the 9 × 9 block
        if (lone) sim.fluid().get<Vec3>("x")[k] = Vec3(0.7f, 0.7f, 0);  // 0.3 m from walls and fluid, h = 0.08 m
        sim.step();
        ASSERT_EQ(sim.fluidNeighbors().count(k) + sim.boundaryNeighbors().count(k) == 0, lone);
        sim.fluid().get<Vec3>("v")[k] = Vec3(50, 0, 0);
        StepGuard guard(limits);
        GuardViolation g;
        for (int c = 0; c < 3 && !g; ++c) g = guard.check(sim);
        if (lone) {
            EXPECT_FALSE(g) << g.quantity;
        } else {
            ASSERT_EQ(g.kind, GuardKind::SpeedBlowUp);
            EXPECT_EQ(g.particle, k);
            EXPECT_NE(g.quantity.find("speed |v| = 50 m/s, above the limit of 5 m/s for 3 steps in a row"),
                      std::string::npos) << g.quantity;
        }
    }
}

// The run's start-up warnings (app/run/run_limits.cpp): a time_step.max above 0.2 sqrt(r/g) (6.4 ms at r = 1 cm)
// and a viscous step limit below time_step.min are named with the setting to change; a scene within both
// limits prints neither.
TEST(RunWarningsCli, ATooLongMaximumStepAndATooStiffViscosityAreNamedAndAQuietSceneWarnsOfNothing) {
    const fs::path work = test::scratchPath("run_warnings");
    fs::remove_all(work);
    fs::create_directories(work);
    // Not --quiet, which prints errors only. The stiff scene may then stop on a guard: only its warning counts.
    auto run = [&](const std::vector<std::string>& sets, const std::string& name, bool mustFinish = true) {
        std::vector<std::string> args = {"run", test::sourcePath("assets/scenes/dam_break_2d.json"), "--end-time", "0.002",
                                         "--out", (work / name).string(), "--set", "simulation.particle_radius=0.01"};
        for (const std::string& s : sets) args.insert(args.end(), {"--set", s});
        const test::ProcessResult r = test::runSwirl(args, work / (name + ".txt"));
        if (mustFinish) {
            EXPECT_EQ(r.exitCode, 0) << r.output;
        }
        return r.output;
    };
    const std::string quiet = run({"simulation.time_step.max=0.005"}, "quiet");
    EXPECT_EQ(quiet.find("warning:"), std::string::npos) << quiet;
    const std::string longStep = run({"simulation.time_step.max=0.02"}, "long_step");
    EXPECT_NE(longStep.find("warning: simulation.time_step.max = 0.02 s is long for r = 0.01 m"), std::string::npos) << longStep;
    EXPECT_NE(longStep.find("--set simulation.time_step.max="), std::string::npos) << longStep;
    const std::string stiff = run({"effects.viscosity={\"nu\":10}", "simulation.time_step.min=0.0001"}, "stiff", false);
    EXPECT_NE(stiff.find("warning: the viscosity needs time steps of at most"), std::string::npos) << stiff;
    if (!HasFailure()) fs::remove_all(work);
}
