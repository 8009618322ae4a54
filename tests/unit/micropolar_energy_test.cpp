// The bounded micropolar mode (fluid/effects/micropolar.h, design note) on the properties it promises: in a
// closed tank nothing does work on the fluid, so its energy E = Σ m (½|v|² − g·x + ½ Θ |ω|²) can only fall;
// with a motor it can rise by the work the motor's body does on the fluid and no more; linear momentum is
// still exchanged pairwise; and the water stays livelier than classical SPH. The tank is the benchmark of
// docs/micropolar.md (assets/scenes/closed_tank_2d.json, the scene of the authors' library measurements in
// ../shared/peer).
#include "cli_process.h"
#include "test_util.h"

#include "fluid/effects/micropolar.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

using namespace swirl;

namespace {

Micropolar& micropolarOf(Simulation& sim) {
    if (Micropolar* m = sim.findEffect<Micropolar>()) return *m;
    throw std::logic_error("no micropolar effect");
}

// Σ m (½|v|² − g·x) (+ ½ Θ Σ m |ω|² with micropolar) and Σ m |∇×v|² (difference curl, fluid neighbors).
struct Sample {
    double time = 0, energy = 0, kinetic = 0, enstrophy = 0;
};
Sample sample(Simulation& sim, double theta) {
    Sample s;
    s.time = sim.time();
    const auto& x = sim.fluid().get<Vec3>("x");
    const auto& v = sim.fluid().get<Vec3>("v");
    const double m = sim.particleMass();
    const OperatorContext ops = sim.operators();
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
        s.kinetic += 0.5 * m * v[i].cast<double>().squaredNorm();
        s.energy -= m * sim.gravity().dot(x[i].cast<double>());
        if (sim.stepCount() > 0)  // the neighbor lists exist once a step has searched
            s.enstrophy += m * differenceCurl(ops, i, v.data(), nullptr, false).cast<double>().squaredNorm();
    }
    s.energy += s.kinetic;
    if (sim.fluid().has("micropolar.omega")) {
        const auto& w = sim.fluid().get<Vec3>("micropolar.omega");
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) s.energy += 0.5 * m * theta * w[i].cast<double>().squaredNorm();
    }
    return s;
}

// The closed tank for `seconds`, one sample per 0.05 s.
std::vector<Sample> runTank(const std::vector<std::string>& overrides, double seconds, int dimension = 2) {
    std::vector<std::string> o = overrides;
    if (dimension == 3) {
        // 0.8 × 0.6 × 0.3 m, a 0.3 × 0.4 × 0.3 m block, r = 1 cm (4,500 particles).
        o.push_back("simulation.dimension=3");
        o.push_back("simulation.particle_radius=0.01");
        o.push_back("fluid.blocks=[{\"min\":[0,0,0],\"max\":[0.3,0.4,0.3]}]");
        o.push_back("boundaries=[{\"shape\":\"box\",\"min\":[0,0,0],\"max\":[0.8,0.6,0.3],\"inside\":true}]");
        o.push_back("effects.gravity.g=[0,-9.81,0]");
    }
    BuiltScene scene = test::buildShipped("assets/scenes/closed_tank_2d.json", o);
    Simulation& sim = *scene.simulation;
    std::vector<Sample> out{sample(sim, 2.0)};
    for (int k = 1; k <= int(seconds * 20 + 0.5); ++k) {
        while (sim.time() < k * 0.05 - 1e-9) sim.step(k * 0.05);
        out.push_back(sample(sim, 2.0));
    }
    return out;
}

double maxEnergy(const std::vector<Sample>& r) {
    double e = r.front().energy;
    for (const Sample& s : r) e = std::max(e, s.energy);
    return e;
}
double mean(const std::vector<Sample>& r, double from, double Sample::*field) {
    double sum = 0;
    int n = 0;
    for (const Sample& s : r)
        if (s.time >= from - 1e-9) sum += s.*field, ++n;
    return sum / std::max(1, n);
}
// The largest rise of E over any later time: max_{s < t} E(t) − E(s).
double largestRise(const std::vector<Sample>& r, double from) {
    double low = 1e300, rise = 0;
    for (const Sample& s : r) {
        if (s.time < from - 1e-9) continue;
        low = std::min(low, s.energy);
        rise = std::max(rise, s.energy - low);
    }
    return rise;
}

}  // namespace

// ν_t = 0.3, the paper's largest value, with all of the dissipation given back (β = 1, the loosest bound),
// for a minute of a closed tank: the printed model reaches four times
// E(0) and blows up at 2.3 s in this tank (docs/micropolar.md); the bounded mode's energy stays at or below
// where it started, and once the collapse is over (t ≥ 10 s) it never climbs back by more than 0.5 % of
// E(0): the transfer gives back dissipation, it does not pump. (Without the debt of micropolar.h the
// energy climbed 1.9 J/m, 0.8 % of E(0), between 8 and 60 s.)
TEST(MicropolarBounded, ClosedTankEnergyNeverExceedsItsStartOverAMinuteAtTheLargestTransfer) {
    const auto run = runTank({"effects.micropolar.transfer=0.3", "effects.micropolar.restitution=1"}, 60.0);
    const double e0 = run.front().energy;
    const double rise = largestRise(run, 10.0);
    std::printf("  E(0) = %.2f J/m, max E = %.2f J/m, E(60 s) = %.2f J/m, largest rise after 10 s %.3f J/m\n", e0,
                maxEnergy(run), run.back().energy, rise);
    // E(0) is the largest value up to float round-off of the sums (1e-6 relative).
    EXPECT_LE(maxEnergy(run), e0 * (1 + 1e-6));
    EXPECT_LT(rise, 0.005 * e0);
    EXPECT_GT(run.back().kinetic, 0) << "the water is still moving";
}

// The same tank in 3D for 3 s (r = 1 cm, 4,500 particles), β = 1.
TEST(MicropolarBounded, ClosedTankEnergyNeverExceedsItsStartIn3D) {
    const auto run = runTank({"effects.micropolar.transfer=0.3", "effects.micropolar.restitution=1"}, 3.0, 3);
    const double e0 = run.front().energy;
    std::printf("  3D: E(0) = %.3f J, max E = %.3f J, E(3 s) = %.3f J, KE(3 s) = %.4f J\n", e0, maxEnergy(run),
                run.back().energy, run.back().kinetic);
    EXPECT_LE(maxEnergy(run), e0 * (1 + 1e-6));
}

// Turbulence kept: over 2–8 s of the tank, ν_t = 0.2 bounded at the default β = 0.5 keeps more enstrophy and
// more kinetic energy than classical SPH. The flow after the collapse is chaotic, so one run says little: over
// 23 starts that differ by a uniform initial velocity of 0–9 cm/s (2026-12-24, docs/micropolar.md section 6),
// the enstrophy ratio was 1.37–1.61 (mean 1.51) and the kinetic energy ratio 0.97–1.50 (mean 1.30). The test
// averages three starts (0, 1 and 2 cm/s; measured 1.44× and 1.22×, the 2 cm/s start among the worst; a
// portable build, whose rounding gives other trajectories, 1.08× for the kinetic energy); the bounds are 1.3× for
// the enstrophy and more than classical SPH's for the kinetic energy: the mean of three draws from 0.97–1.50 falls
// below 1.1× in one build of three, below 1× only three standard deviations from the 23 starts' mean.
TEST(MicropolarBounded, KeepsMoreKineticEnergyAndEnstrophyThanClassicalSph) {
    double kc = 0, km = 0, ec = 0, em = 0;
    for (const char* u : {"0", "0.01", "0.02"}) {
        const std::string start = std::string("fluid.blocks[0].velocity=[") + u + ",0]";
        const auto csph = runTank({"effects.micropolar.transfer=0", start}, 8.0);
        const auto mpsph = runTank({"effects.micropolar.transfer=0.2", start}, 8.0);
        const double k1 = mean(csph, 2.0, &Sample::kinetic), k2 = mean(mpsph, 2.0, &Sample::kinetic);
        const double e1 = mean(csph, 2.0, &Sample::enstrophy), e2 = mean(mpsph, 2.0, &Sample::enstrophy);
        std::printf("  u0 = %s m/s, mean over 2-8 s: kinetic CSPH %.2f, bounded %.2f J/m (%.2fx); enstrophy %.4g, %.4g (%.2fx)\n",
                    u, k1, k2, k2 / k1, e1, e2, e2 / e1);
        kc += k1, km += k2, ec += e1, em += e2;
        EXPECT_LE(maxEnergy(mpsph), mpsph.front().energy * (1 + 1e-6));
    }
    std::printf("  means' ratio: kinetic %.2fx, enstrophy %.2fx\n", km / kc, em / ec);
    EXPECT_GT(em, 1.3 * ec);
    EXPECT_GT(km, kc);
}

// A free blob (no walls, no gravity) turning as a rigid body, with ω at eq. (9)'s fixed point ½ ∇×v = Ω:
// the printed transfer's power there is (ν_t/2) Σ m |∇×v|² > 0 and nothing dissipates much, so the limiter
// must act (s < 1). Every pair term is scaled by the same s, so the transfer's velocity change
// s Δt Σ m a_t is still zero to float round-off of the pair sums.
TEST(MicropolarBounded, ExchangesLinearMomentumPairwiseWhileLimited) {
    BuiltScene s = test::buildFromJson(
        {{"simulation", {{"dimension", 3}, {"particle_radius", 0.01}, {"sort_every", 0}}},
         {"fluid", {{"blocks", Json::array({{{"min", {0, 0, 0}}, {"max", {0.28, 0.28, 0.28}}}})}}},
         {"effects", {{"micropolar", {{"transfer", 0.3}}}}}});
    Simulation& sim = *s.simulation;
    auto& v = sim.fluid().get<Vec3>("v");
    auto& w = sim.fluid().get<Vec3>("micropolar.omega");
    const auto& x = sim.fluid().get<Vec3>("x");
    const Vec3 spin(0, 0, 2);  // rad/s
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
        v[i] = spin.cross(x[i] - Vec3::Constant(0.14f));
        w[i] = spin;
    }
    const auto& at = sim.fluid().get<Vec3>("micropolar.transfer_linear");
    double worst = 0, smallestScale = 1;
    for (int k = 0; k < 20; ++k) {
        sim.step();
        const MicropolarBudget& b = micropolarOf(sim).lastBudget();
        if (k == 0 || b.scale >= 1) continue;
        smallestScale = std::min(smallestScale, b.scale);
        Vec3d p = Vec3d::Zero();
        double scale = 0;
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
            p += sim.particleMass() * at[i].cast<double>();
            scale += sim.particleMass() * at[i].cast<double>().norm();
        }
        worst = std::max(worst, p.norm() / scale);
    }
    std::printf("  smallest transfer scale %.3f, max |Σ m a_t| / Σ m |a_t| = %.3e\n", smallestScale, worst);
    ASSERT_LT(smallestScale, 1.0) << "the limiter must act for the test to mean something";
    EXPECT_LT(worst, 1e-6);  // as LinearMomentumExchangeIsPairwiseAntisymmetric: float round-off of ~40 terms
}

// A 60 RPM paddle on a motor in a closed tank, ν_t = 0.3: the fluid's energy may rise by the work the
// paddle does on it (−Σ (F·V + τ·Ω) Δt, reported by the coupling) and by nothing else; with the spin exchange
// (body_spin) too, whose torque is part of that work.
TEST(MicropolarBounded, MotorTankEnergyStaysWithinTheMotorsWork) {
    for (bool bodySpin : {false, true}) {
        SCOPED_TRACE(bodySpin ? "body_spin" : "no body_spin");
        BuiltScene s = test::buildFromJson(
            {{"simulation", {{"dimension", 2}, {"particle_radius", 0.005}, {"time_step", {{"max", 0.002}}}}},
             {"fluid", {{"blocks", Json::array({{{"min", {0, 0}}, {"max", {0.6, 0.3}}}})}}},
             {"boundaries", Json::array({{{"shape", "box"}, {"min", {0, 0}}, {"max", {0.6, 0.5}}, {"inside", true}}})},
             {"rigid_bodies", Json::array({{{"name", "paddle"}, {"shape", "box"}, {"size", {0.2, 0.03}}, {"position", {0.3, 0.15}},
                                            {"type", "motor"}, {"density", 1000}, {"motor", {{"rpm", 60}, {"max_torque", 500}}}}})},
             {"effects", {{"gravity", {{"g", {0, -9.81}}}}, {"xsph", {{"epsilon", 0.002}}}, {"micropolar", {{"transfer", 0.3}, {"body_spin", bodySpin}}}}}});
        Simulation& sim = *s.simulation;
        Micropolar& mp = micropolarOf(sim);
        const double e0 = mp.fluidEnergy(sim);
        double work = 0, worst = -1e300, workEnd = 0;
        while (sim.time() < 2.0 - 1e-9) {
            sim.step(2.0);
            work += sim.boundaryWork();
            worst = std::max(worst, mp.fluidEnergy(sim) - e0 - work);
            workEnd = work;
        }
        std::printf("  motor work on the fluid %.3f J/m, final E - E0 %.3f J/m, max (E - E0 - W) %.4f J/m\n", workEnd,
                    mp.fluidEnergy(sim) - e0, worst);
        ASSERT_GT(workEnd, 0.1) << "the paddle must have worked on the water";
        // Round-off and the step-to-step timing of the reported work: 1 % of the work done.
        EXPECT_LT(worst, 0.01 * workEnd);
    }
}

namespace {

// The rows of an energy.csv after its header, each as its numbers; `header` gets the header line.
std::vector<std::vector<double>> readEnergyCsv(const std::filesystem::path& file, std::string& header) {
    std::ifstream in(file);
    std::vector<std::vector<double>> rows;
    if (!std::getline(in, header)) return rows;
    for (std::string line; std::getline(in, line);) {
        std::vector<double> c;
        std::istringstream cells(line);
        for (std::string cell; std::getline(cells, cell, ',');) c.push_back(std::stod(cell));
        rows.push_back(c);
    }
    return rows;
}

}  // namespace

// The CLI writes energy.csv as documented (app/output/energy_writer.h): one row per frame, total = kinetic +
// potential + rotational, and in the closed tank the total never above its first row. Nothing works on that tank
// from outside and it has no viscosity, so everything it loses is the numerics', and the bounded transfer
// (β = 0.5) has added at most half of that (plus one step's budget, 1 % of it here at most).
TEST(EnergyOutput, ClosedTankCsvHasOneRowPerFrameAndTheTotalNeverRises) {
    const test::ScratchDir work("energy_csv_test");
    const std::filesystem::path dir = work / "out";
    const test::ProcessResult r = test::runSwirl({"run", test::sourcePath("assets/scenes/closed_tank_2d.json"), "--end-time", "0.5",
                                      "--out", dir.string(), "--quiet"},
                                     (work / "log.txt").string());
    ASSERT_EQ(r.exitCode, 0) << r.output;
    std::string header;
    const auto csv = readEnergyCsv(dir / "energy.csv", header);
    EXPECT_EQ(header.rfind("frame,time_s,kinetic_J,potential_J,rotational_J,total_J,enstrophy_kg_per_s2", 0), 0u) << header;
    int rows = 0;
    double e0 = 0;
    for (const std::vector<double>& c : csv) {
        ASSERT_EQ(c.size(), 17u);
        ++rows;
        EXPECT_EQ(int(c[0]), rows);
        EXPECT_NEAR(c[1], 0.05 * (rows - 1), 1e-9);                 // 20 fps
        EXPECT_NEAR(c[5], c[2] + c[3] + c[4], 1e-6 * std::abs(c[5]));  // total = kinetic + potential + rotational
        if (rows == 1) e0 = c[5];
        EXPECT_LE(c[5], e0 * (1 + 1e-6)) << "frame " << rows;
        EXPECT_GE(c[8], 0.0);
        EXPECT_LE(c[8], 1.0);  // transfer scale s ∈ [0, 1]
        EXPECT_EQ(c[12], 0.0);  // a closed tank keeps its fluid
        EXPECT_EQ(c[14], 0.0);  // no lid, emitter or torque
        EXPECT_EQ(c[15], 0.0);  // no viscosity
        EXPECT_NEAR(c[16], e0 - c[5] + c[9], 1e-6 * std::abs(e0));  // numerical = E0 − E + injected
        EXPECT_LE(c[9], 0.5 * c[16] * 1.01 + 1e-8 * std::abs(e0)) << "frame " << rows;  // the file keeps 9 digits
    }
    EXPECT_EQ(rows, 11);  // t = 0, 0.05, …, 0.5
}

// A driven scene: the propeller basin (r = 3 cm, 0.5 s, bounded ν_t = 0.2, β = 0.5), whose motor's work enters
// energy.csv's numerical_dissipation_J through body_work_J. The transfer binds there (s < 1 from t ≈ 0.4 s), and
// what it added stays within β times the numerics' loss at every frame: the file's columns add up as the
// budget does (measured at 0.48 s: 44.9 J added, 97.3 J of numerical dissipation, 120 J of motor work).
TEST(EnergyOutput, ThePropellersTransferStaysWithinHalfTheNumericalDissipationTheFileReports) {
    const test::ScratchDir work("energy_csv_propeller");
    const std::filesystem::path dir = work / "out";
    const test::ProcessResult r =
        test::runSwirl({"run", test::sourcePath("assets/scenes/propeller.json"), "--set", "simulation.particle_radius=0.03",
                        "--set", "outputs={\"energy\":{}}", "--end-time", "0.5", "--out", dir.string(), "--quiet"},
                       (work / "log.txt").string());
    ASSERT_EQ(r.exitCode, 0) << r.output;
    std::string header;
    const auto csv = readEnergyCsv(dir / "energy.csv", header);
    ASSERT_GE(csv.size(), 12u);
    bool bound = false;
    for (const std::vector<double>& c : csv) {
        ASSERT_EQ(c.size(), 17u);
        bound = bound || c[8] < 1;
        EXPECT_LE(c[9], 0.5 * c[16] * 1.01 + 1e-8 * std::abs(csv[0][5])) << "t = " << c[1];
    }
    EXPECT_TRUE(bound) << "the transfer never bound: the case does not test the budget";
    EXPECT_GT(csv.back()[7], 10.0);  // the motor has worked on the fluid
}

namespace {

// The lid-driven cavity at Re = 10000, r = 1 cm, ghost walls, MPSPH in the bounded mode at ν_t = 0.05, β = restitution.
BuiltScene boundedCavity(double restitution) {
    return test::buildShipped("assets/scenes/cavity_2d.json",
                              {"simulation.particle_radius=0.01",
                               "effects={\"micropolar\":{\"transfer\":0.05,\"viscosity\":0.0001,\"restitution\":" +
                                   std::to_string(restitution) + "},\"xsph\":{\"epsilon\":0.002},\"no_slip_walls\":{}}"});
}

}  // namespace

// A lid does work on the fluid through ν Δv (ghost walls) and XSPH; those effects report it, so that the bounded
// transfer's budget does not take the lid's input for energy the numerics made. The lid-driven cavity at
// Re = 10000 (r = 1 cm, 5 s): the transfer acts (before the lid's work was reported it never did: s = 0 in every
// step, docs/micropolar.md), and from t = 0.1 s on the fluid's energy grows by no more than the lid's work.
// (The lid's impulsive start puts 0.37 J more than its counted work into the fluid in the first 4 steps,
// through the pressure solve, whose work at a lid is not counted; that is the solver's, with or without micropolar.)
TEST(MicropolarBounded, LidDrivenCavityTransferActsWithinTheLidsWork) {
    BuiltScene s = boundedCavity(0.5);
    Simulation& sim = *s.simulation;
    Micropolar& mp = micropolarOf(sim);
    double lidWork = 0, injected = 0, worst = -1e300, e1 = 0, lid1 = 0;
    bool settled = false;
    while (sim.time() < 5.0 - 1e-9) {
        sim.step(5.0);
        lidWork += sim.externalPower() * sim.dt() + sim.exchangedEnergy();
        injected += mp.lastBudget().injected;
        if (!settled && sim.time() >= 0.1) settled = true, e1 = mp.fluidEnergy(sim), lid1 = lidWork;
        if (settled) worst = std::max(worst, mp.fluidEnergy(sim) - e1 - (lidWork - lid1));
    }
    std::printf("  lid work %.3f J, transfer added %.3f J, E(5 s) - E(0.1 s) %.3f J, max (ΔE - lid work) %.4f J\n", lidWork,
                injected, mp.fluidEnergy(sim) - e1, worst);
    ASSERT_GT(lidWork - lid1, 1.0);
    EXPECT_GT(injected, 0.01 * lidWork);
    EXPECT_LT(worst, 0.01 * (lidWork - lid1));  // round-off and the step-to-step timing of the reported work
}

// The bounded transfer gives back numerical dissipation only (micropolar.h): what the physical viscosity ν Δv takes
// out is reported by the viscous effects (Simulation::physicalPower) and kept out of its budget. The lid-driven
// cavity at Re = 10000, r = 1 cm, β = 1 so that the transfer takes all it may, 0.1–5 s: the numerical loss
// N = E(0.1 s) − E(5 s) + the lid's work + the physical power's energy + what the transfer added, and the
// transfer may add at most β N (to one step's budget). ν Δv takes out 2.2 times N here (3.1 times over
// 60 s); while its dissipation was in the budget, the transfer added β times the whole loss and the cavity spun up
// (docs/micropolar.md).
TEST(MicropolarBounded, GivesBackNoneOfThePhysicalViscositysDissipation) {
    BuiltScene s = boundedCavity(1.0);
    Simulation& sim = *s.simulation;
    Micropolar& mp = micropolarOf(sim);
    while (sim.time() < 0.1 - 1e-9) sim.step(0.1);
    const double e1 = mp.fluidEnergy(sim);
    double lidWork = 0, physical = 0, injected = 0, largestBudget = 0;
    while (sim.time() < 5.0 - 1e-9) {
        sim.step(5.0);
        lidWork += sim.externalPower() * sim.dt() + sim.exchangedEnergy();
        physical += sim.physicalPower() * sim.dt();
        injected += mp.lastBudget().injected;
        largestBudget = std::max(largestBudget, mp.lastBudget().budget);
    }
    const double numerical = e1 - mp.fluidEnergy(sim) + lidWork + physical + injected;
    std::printf("  0.1-5 s: lid work %.3f J, viscous dissipation %.3f J, numerical loss %.3f J, transfer added %.3f J\n", lidWork,
                -physical, numerical, injected);
    ASSERT_GT(-physical, numerical);  // the case tells the two apart
    ASSERT_GT(numerical, 0.0);
    EXPECT_GT(injected, 0.1 * numerical);  // the transfer acts
    EXPECT_LE(injected, numerical + largestBudget);
}
