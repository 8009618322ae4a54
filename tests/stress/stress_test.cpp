// Stress suite: hard cases stepped in-process with per-step checks. StressShort runs in the
// default suite (each case at its scene's resolution, seconds of wall time); StressFull runs them longer and
// finer (label stress_long, excluded from the default run).
//
// Per step: no NaN/Inf; no fluid particle outside the domain (in an open-top tank, where splashes may leave over
// the walls: none under the floor); no fluid particle centre deeper than one particle radius r inside a disc or box body (a
// particle that far in has passed the body's boundary layer, whose samples sit 1.2 r below the surface);
// the constant-density solve within its tolerance on every step that did not hit the iteration cap (those
// are counted); and the mechanical energy (fluid and bodies: kinetic, potential above y = 0, rotational)
// never above its initial value plus the work the motors did by more than kEnergyMargin of E0.
// A case that must fail names the guard that has to stop it (the run-time guards of the CLI, with its
// limits): the stop itself, with its message, is then the property.
#include "app/run/run_limits.h"
#include "coupling/rigid_coupling.h"
#include "fluid/step_guard.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

using namespace swirl;

namespace {

// 1 % of the initial energy allows for the solver's residual compression (0.01 % mean density error moves
// the potential energy by far less) and for the discrete impact of a body, and is far below what an unstable
// coupling adds (an explosion multiplies the kinetic energy). Motors add their work ∫ τ ω dt to the budget.
constexpr double kEnergyMargin = 0.01;
// The run-time guard's leak tolerance (fluid/step_guard.h): 0.1 % of the fluid, one particle in a 1000-particle
// case. Only the 10 ρ0 disc's landing squeezes one through the floor (the film under it is thinner than a
// particle); every leak is counted and printed.
const double kLeakFraction = StepGuardSettings{}.maxLeakFraction;

struct StressCase {
    std::string scene;   // tests/stress/<scene>.json, or a path from the source root (with a '/')
    double shortEnd;     // s, default suite, at the scene's resolution
    double fullEnd;      // s, stress_long label
    // Overrides of the full run: by default half the particle radius of the 1 cm scenes, at Δt_max = 2 ms.
    std::vector<std::string> fullOverrides = {"simulation.particle_radius=0.005", "simulation.time_step.max=0.002"};
    // A failure found and not yet fixed: the full run is skipped with this text (ctest lists it as skipped)
    // unless SWIRL_STRESS_KNOWN_ISSUES=1, so that the suite stays green and the issue stays visible.
    std::string knownIssue = "";
    // The guard that must stop this case (None: it must run to the end).
    GuardKind mustStopWith = GuardKind::None;
    // A divider: no fluid particle centre may pass x = leakPlaneX (the fluid starts below it). NaN: none.
    double leakPlaneX = std::numeric_limits<double>::quiet_NaN();
    std::vector<std::string> shortOverrides = {};
};

// gtest prints the parameter into the ctest name: the scene, not the struct's bytes.
void PrintTo(const StressCase& c, std::ostream* os) { *os << c.scene; }

std::vector<StressCase> stressCases() {
    // At r = 5 mm this 10 ρ0 disc lands at 2.8 m/s through a fluid film thinner than a particle: unless Bullet's
    // contact takes over one particle diameter before the surfaces meet (simulation.rigid_contact_gap), the film
    // jets out (+17 % of E0 measured without the gap).
    StressCase heavy{"heavy_body_drop_2d", 0.5, 3.0};
    heavy.shortOverrides = {"simulation.particle_radius=0.005", "simulation.time_step.max=0.002"};  // the landing
    StressCase extreme{"micropolar_extreme_2d", 1.5, 1.5};
    extreme.mustStopWith = GuardKind::SpeedBlowUp;  // the growing mode of eqs. (8)–(9) at ν_t/√Θ = 4.5 m/s
    // The bounded mode at the same values runs to the end within the energy margin.
    StressCase extremeBounded{"micropolar_extreme_bounded_2d", 1.5, 1.5};
    StressCase collide{"two_bodies_collide_2d", 0.6, 2.0};  // the same contact gap: without it one particle ends inside a disc
    collide.shortOverrides = heavy.shortOverrides;
    // The impulsive start at r = 5 mm: unless a motor at its torque limit (and in its first step) responds to the
    // pressure solve as a free rotor, the fluid gains 24 % of E0 more than the motor puts in (measured without it).
    StressCase paddleFast{"paddle_1500rpm_2d", 0.02, 0.5};
    paddleFast.shortOverrides = heavy.shortOverrides;  // the impulsive start
    StressCase divider{"thin_divider_dam_break_2d", 1.2, 2.0};
    divider.leakPlaneX = 0.6;
    StressCase fine{"fine_small_tank_2d", 0.4, 0.8};
    fine.fullOverrides = {"simulation.particle_radius=0.0005"};
    StressCase coarse{"coarse_large_tank_2d", 2.0, 4.0};
    coarse.fullOverrides = {"simulation.particle_radius=0.025", "simulation.time_step.max=0.005"};
    // 3D, full runs only (the short run is a few steps, so that the scene is covered by the default suite).
    StressCase prop1500{"assets/scenes/propeller.json", 0.01, 0.5};
    prop1500.shortOverrides = {"simulation.particle_radius=0.02", "rigid_bodies[0].motor.rpm=1500",
                               "rigid_bodies[0].motor.max_torque=10000", "outputs={}"};
    prop1500.fullOverrides = {"simulation.particle_radius=0.015", "rigid_bodies[0].motor.rpm=1500",
                              "rigid_bodies[0].motor.max_torque=10000", "outputs={}"};
    StressCase prop20{"assets/scenes/propeller.json", 0.01, 20.0};
    prop20.shortOverrides = {"simulation.particle_radius=0.02", "outputs={}"};
    prop20.fullOverrides = {"simulation.particle_radius=0.015", "outputs={}"};
    return {heavy,
            {"light_body_drop_2d", 1.5, 3.0},
            {"water_drop_5m_2d", 1.4, 2.5},
            {"body_overlaps_fluid_2d", 1.5, 3.0},
            collide,
            {"paddle_150rpm_2d", 1.0, 2.0},
            paddleFast,
            divider,
            extreme,
            extremeBounded,
            fine,
            coarse,
            prop1500,
            prop20};
}

std::string caseId(const StressCase& c) {
    if (c.scene.find('/') == std::string::npos) return c.scene;
    // assets/scenes/propeller.json at 1500 RPM -> propeller_1500rpm, at 20 s -> propeller_20s.
    std::string id = c.scene.substr(c.scene.rfind('/') + 1);
    id = id.substr(0, id.find('.'));
    for (const std::string& o : c.shortOverrides)
        if (o.find("rpm=") != std::string::npos) return id + "_" + o.substr(o.find('=') + 1) + "rpm";
    return id + "_" + std::to_string(int(c.fullEnd)) + "s";
}

// Bodies the harness can account for: discs/spheres and boxes (rotational energy ½ ωᵀ I ω with the
// analytic inertia, and the inside test); other shapes enter with their translational and potential energy
// only (a looser bound: a motor's work then also pays for its own spin).
struct BodyGeometry {
    std::string shape;
    double radius = 0;
    Vec3d half{0, 0, 0};
};

double bodyEnergy(const BodyState& b, const BodyGeometry& geo, int dim, double g) {
    double rotational = 0;
    const double w2 = b.angularVelocity.squaredNorm();
    if (geo.shape == "sphere")
        rotational = 0.5 * (dim == 2 ? 0.5 : 0.4) * b.mass * geo.radius * geo.radius * w2;
    else if (geo.shape == "box" && dim == 2)
        rotational = 0.5 * b.mass * (4 * geo.half.x() * geo.half.x() + 4 * geo.half.y() * geo.half.y()) / 12 * w2;
    return 0.5 * b.mass * b.linearVelocity.squaredNorm() + rotational + b.mass * g * b.centreOfMass.y();
}

// Whether fluid centre p lies deeper than `depth` inside the body.
bool deepInside(const BodyState& b, const BodyGeometry& geo, int dim, const Vec3d& p, double depth) {
    const Vec3d local = b.orientation.conjugate() * (p - b.centreOfMass);
    if (geo.shape == "sphere") {
        const Vec3d d = dim == 2 ? Vec3d(local.x(), local.y(), 0) : local;
        return d.norm() < geo.radius - depth;
    }
    if (geo.shape == "box") {
        for (int k = 0; k < dim; ++k)
            if (std::abs(local[k]) > geo.half[k] - depth) return false;
        return true;
    }
    return false;
}

void runCase(const StressCase& c, double endTime, const std::vector<std::string>& overrides) {
    const std::string path = c.scene.find('/') == std::string::npos ? "tests/stress/" + c.scene + ".json" : c.scene;
    const Json resolved = loadScene(test::sourcePath(path), overrides);
    BuiltScene s = buildScene(resolved, test::sourcePath(path));
    Simulation& sim = *s.simulation;
    const int dim = sim.dimension();
    std::vector<BodyGeometry> geometry;
    for (const Json& b : resolved["rigid_bodies"]) {
        BodyGeometry geo{b["shape"].get<std::string>()};
        if (geo.shape == "sphere") geo.radius = b["radius"].get<double>();
        if (geo.shape == "box")
            for (int k = 0; k < dim; ++k) geo.half[k] = 0.5 * b["size"][k].get<double>();
        geometry.push_back(geo);
    }
    const double g = sim.gravity().norm(), r = sim.settings().particleRadius;
    auto energy = [&] {
        const Diagnostics d = sim.diagnostics();  // fluid: ½ m v² and −m g·x = m g y
        double e = d.kineticEnergy + d.potentialEnergy;
        if (s.rigid)
            for (std::size_t k = 0; k < s.rigid->states().size(); ++k)
                e += bodyEnergy(s.rigid->states()[k], geometry[k], dim, g);
        return e;
    };
    const double e0 = energy();
    StepGuardSettings gs;  // as `swirl run` sets them
    gs.closedDomain = s.closedDomain;
    gs.maxSpeed = blowUpSpeed(sceneSpeedScale(sim, s.rigid));
    StepGuard guard(gs);
    const double tolerance = sim.settings().pressure.maxDensityErrorPercent;
    const Aabb dom = sim.settings().domain;
    long capped = 0;
    double maxDensityError = 0, maxGain = -1e300, maxCompression = 0, motorWork = 0;
    std::string stopped;
    std::size_t maxLeaked = 0;
    // SWIRL_STRESS_TRACE=1 prints the energy budget of every step (for finding where a gain comes from).
    const char* traceEnv = std::getenv("SWIRL_STRESS_TRACE");
    const bool trace = traceEnv && std::string(traceEnv) == "1";
    std::vector<double> motorSpeedBefore;  // rad/s about the hinge axis, at the start of the step
    if (s.rigid)
        for (std::size_t k = 0; k < s.rigid->states().size(); ++k) {
            const BodyState& b = s.rigid->states()[k];
            motorSpeedBefore.push_back(b.motion == BodyMotion::Motor ? s.rigid->motorSpeed(k) : 0.0);  // starts at speed
        }
    while (sim.time() < endTime - 1e-9) {
        sim.step(endTime);
        const StepReport& rep = sim.lastStep();
        const GuardViolation v = guard.check(sim);
        if (v && v.kind == c.mustStopWith) {
            stopped = std::string(guardKindName(v.kind)) + " at step " + std::to_string(v.step) + ", t = " +
                      std::to_string(v.time) + " s: " + v.quantity;
            break;
        }
        ASSERT_FALSE(v) << c.scene << ": " << guardKindName(v.kind) << " at step " << v.step << ", t = " << v.time
                        << ": particle " << v.particle << " at " << v.position.transpose() << ": " << v.quantity;
        const Diagnostics d = sim.diagnostics();
        const auto& x = sim.fluid().get<Vec3>("x");
        std::size_t leaked = 0;
        Vec3d leakedAt{0, 0, 0};
        for (std::size_t i = 0; i < x.size(); ++i) {
            const Vec3d p = x[i].cast<double>();
            // Closed: anything outside the domain has leaked. Open-top tank: splashes may leave over the top and
            // fall outside the walls, so only a particle under the floor has leaked.
            const bool out = (s.closedDomain ? !dom.contains(p) : p.y() < dom.min[1]) ||
                             (!std::isnan(c.leakPlaneX) && p.x() > c.leakPlaneX);
            if (out && leaked++ == 0) leakedAt = p;
        }
        maxLeaked = std::max(maxLeaked, leaked);
        ASSERT_LE(double(leaked), kLeakFraction * double(x.size()))
            << c.scene << ": fluid through a wall at step " << sim.stepCount() << ", t = " << sim.time() << ", first at "
            << leakedAt.transpose();
        if (rep.pressureCapped) {
            ++capped;
        } else if (c.mustStopWith == GuardKind::None) {
            ASSERT_LE(rep.densityErrorPercent, tolerance * (1 + 1e-6)) << c.scene << ": step " << sim.stepCount();
        }
        maxDensityError = std::max(maxDensityError, rep.densityErrorPercent);
        maxCompression = std::max(maxCompression, d.maxDensityErrorPercent);
        if (s.rigid) {
            std::size_t inside = 0;
            for (std::size_t k = 0; k < s.rigid->states().size(); ++k) {
                const BodyState& b = s.rigid->states()[k];
                // τ ω dt at the speed the rotor turned at over the step (the mean of its speeds before and after:
                // below the target when the motor is at its limit).
                if (b.motion == BodyMotion::Motor) {
                    const double speed = b.angularVelocity.dot(b.motorAxis);
                    motorWork += b.motorTorque * 0.5 * (speed + motorSpeedBefore[k]) * rep.dt;
                    motorSpeedBefore[k] = speed;
                }
                for (std::size_t i = 0; i < x.size(); ++i) inside += deepInside(b, geometry[k], dim, x[i].cast<double>(), r);
            }
            ASSERT_EQ(inside, 0u) << c.scene << ": fluid inside a body at step " << sim.stepCount() << ", t = " << sim.time();
        }
        const double gain = (energy() - e0 - motorWork) / e0;
        maxGain = std::max(maxGain, gain);
        if (trace) {
            std::printf("trace %ld t %.5f dt %.2e iters %d/%d%s fluidKE %.3f fluidPE %.3f", sim.stepCount(), sim.time(),
                        rep.dt, rep.pressureIterations, rep.divergenceIterations, rep.pressureCapped ? " capped" : "",
                        d.kineticEnergy, d.potentialEnergy);
            if (s.rigid)
                for (std::size_t k = 0; k < s.rigid->states().size(); ++k) {
                    const BodyState& b = s.rigid->states()[k];
                    std::printf(" body%zu y %.5f vy %.4f w %.2f tau %.1f fy %.1f E %.3f", k, b.centreOfMass.y(), b.linearVelocity.y(),
                                b.angularVelocity.norm(), b.motorTorque, b.fluidForce.y(), bodyEnergy(b, geometry[k], dim, g));
                }
            const auto& rho = sim.fluid().get<Real>("density");
            const auto& v = sim.fluid().get<Vec3>("v");
            std::size_t densest = 0, fastest = 0;
            for (std::size_t i = 0; i < rho.size(); ++i) {
                if (rho[i] > rho[densest]) densest = i;
                if (v[i].squaredNorm() > v[fastest].squaredNorm()) fastest = i;
            }
            std::printf(" vmax %.3f at (%.4f %.4f) comp %.2f at (%.4f %.4f) gain %+.4f\n", d.maxSpeed, x[fastest].x(),
                        x[fastest].y(), d.maxDensityErrorPercent, x[densest].x(), x[densest].y(), 100 * gain);
        }
        if (c.mustStopWith == GuardKind::None) {
            ASSERT_LE(gain, kEnergyMargin) << c.scene << ": energy gain at step " << sim.stepCount() << ", t = " << sim.time();
        }
    }
    if (c.mustStopWith != GuardKind::None) {
        EXPECT_FALSE(stopped.empty()) << c.scene << ": should have been stopped by the " << guardKindName(c.mustStopWith)
                                      << " guard, ran to t = " << sim.time();
        std::printf("stress %-24s stopped as it must: %s\n", caseId(c).c_str(), stopped.c_str());
    }
    std::printf("stress %-24s t = %.2f s  %ld steps  %zu particles  max mean density error %.4f %% (tol %.4f %%)  "
                "capped steps %ld  max particle compression %.1f %%  max energy gain %+.3f %% of E0 (margin %.1f %%, "
                "motor work %.4g J)  leaked %zu\n",
                caseId(c).c_str(), sim.time(), sim.stepCount(), sim.fluid().size(), maxDensityError, tolerance, capped,
                maxCompression, 100 * maxGain, 100 * kEnergyMargin, motorWork, maxLeaked);
    ::testing::Test::RecordProperty("steps", std::to_string(sim.stepCount()));
    ::testing::Test::RecordProperty("max_density_error_percent", std::to_string(maxDensityError));
    ::testing::Test::RecordProperty("max_energy_gain_percent", std::to_string(100 * maxGain));
}

class StressShort : public ::testing::TestWithParam<StressCase> {};
class StressFull : public ::testing::TestWithParam<StressCase> {};

// SWIRL_STRESS_SET="path=value;path=value" adds scene overrides to every case (for experiments).
std::vector<std::string> withExtraOverrides(std::vector<std::string> o) {
    const char* extra = std::getenv("SWIRL_STRESS_SET");
    if (!extra) return o;
    std::string all = extra;
    for (std::size_t b = 0; b < all.size();) {
        const std::size_t e = std::min(all.find(';', b), all.size());
        if (e > b) o.push_back(all.substr(b, e - b));
        b = e + 1;
    }
    return o;
}

// SWIRL_STRESS_END=T ends the run at T s instead (for sweeps over many variants of one event, such as a landing).
double endTimeOr(double end) {
    const char* t = std::getenv("SWIRL_STRESS_END");
    return t ? std::atof(t) : end;
}

TEST_P(StressShort, StaysStable) {
    runCase(GetParam(), endTimeOr(GetParam().shortEnd), withExtraOverrides(GetParam().shortOverrides));
}
// At r = 5 mm the default Δt_max of 5 ms is too long for a 0.4 m pool: even without a body, the pool at rest
// explodes at step 27 (the leak guard stops it; the solver converges on the mean and never hits its cap).
// The shipped 2D scenes at 5 mm use 2 ms, as here.
TEST_P(StressFull, StaysStable) {
    const char* known = std::getenv("SWIRL_STRESS_KNOWN_ISSUES");
    if (!GetParam().knownIssue.empty() && !(known && std::string(known) == "1"))
        GTEST_SKIP() << "known issue: " << GetParam().knownIssue;
    runCase(GetParam(), endTimeOr(GetParam().fullEnd), withExtraOverrides(GetParam().fullOverrides));
}

auto caseName = [](const ::testing::TestParamInfo<StressCase>& info) { return caseId(info.param); };
INSTANTIATE_TEST_SUITE_P(Cases, StressShort, ::testing::ValuesIn(stressCases()), caseName);
INSTANTIATE_TEST_SUITE_P(Cases, StressFull, ::testing::ValuesIn(stressCases()), caseName);

}  // namespace
