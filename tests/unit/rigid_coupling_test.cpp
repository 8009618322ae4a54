// Two-way rigid coupling: the forces the fluid exerts on bodies against hydrostatics and Archimedes,
// momentum exchange, and bodies that come to rest where physics says they should.
//
// The 2D scenes run at r = 0.01 m (a few thousand particles), the 3D ones at r = 0.02 m and 0.015 m, so the
// suite stays fast. Every tolerance carries its reason on its line, of one of three kinds:
//   - physical: what physics and the discretisation allow (the error measured at this r and at r/2 where the
//     argument needs it), so that a wrong model fails however stable it is;
//   - round-off: an identity that holds exactly but for floating point (pair forces, Newton's second law in
//     Bullet), bounded from the round-off measured in it;
//   - regression pin: the value measured on the reference build (Release: -O3 -march=native, GCC 12, AMD EPYC
//     with AVX-512) within about twice the spread measured across three builds (Release, RelWithDebInfo -O2,
//     Release with SWIRL_NATIVE=OFF), so that a change of the coupling's numbers fails although the physics
//     check still passes. A change that moves a pin on purpose re-measures it on the three builds.
// The measured values, per build, and the old tolerances are in docs/testing.md ("Coupling tolerances"); each
// test prints its values as "measured: KEY = VALUE" lines.
#include "coupling/rigid_coupling.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

using namespace swirl;

namespace {

constexpr double g = 9.81, rho0 = 1000;

// round-off bounds, each about twice the largest value measured over the three builds (see where they are used).
constexpr double kMomentumTolerance = 4e-7;      // fluid + body momentum drift over |P(0)|; measured ≤ 1.8e-7
constexpr double kMotorBalanceTolerance = 6e-7;  // (motor torque − fluid torque) over the torque; measured ≤ 2.6e-7
constexpr double kNewtonTolerance = 2.5e-7;      // newtonResidual; measured ≤ 1.06e-7

// Prints a measured value (the figures of docs/testing.md come from these lines) and records it in the
// test's XML report.
void measured(const std::string& key, double value) {
    std::printf("measured: %s = %.9g\n", key.c_str(), value);
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", value);
    ::testing::Test::RecordProperty(key, text);
}

// A regression pin: `value` within `tolerance` of `pinned`, the value the reference build measured.
void expectPinned(const std::string& key, double value, double pinned, double tolerance) {
    measured(key, value);
    EXPECT_NEAR(value, pinned, tolerance) << key << ": regression pin (docs/testing.md, Coupling tolerances)";
}

Json tank2d(double width, double height, double waterDepth, double waterWidth, double r = 0.01) {
    Json s;
    s["name"] = "coupling_test";
    s["simulation"] = {{"dimension", 2}, {"particle_radius", r}, {"time_step", {{"max", 0.002}}}};
    s["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {waterWidth, waterDepth}}}});
    s["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {width, height}}}});
    s["effects"]["gravity"] = {{"g", {0.0, -g}}};
    s["effects"]["xsph"] = {{"epsilon", 0.1}};  // damps the settling waves, as in the hydrostatic scenes
    return s;
}

Json box(const std::string& name, const std::string& type, double cx, double cy, double w, double h) {
    return {{"name", name}, {"shape", "box"}, {"type", type}, {"position", {cx, cy}}, {"size", {w, h}}};
}

struct Averages {
    Vec3d force{0, 0, 0};           // mean fluid force, N (N/m in 2D)
    Vec3d position{0, 0, 0};        // mean centre of mass, m
    Vec3d velocityChange{0, 0, 0};  // v(until) − v(from), m/s
    double time = 0;                // until − from, s
};

// Runs to `until` (s) and returns the body's fluid force and position averaged over [from, until].
Averages settle(BuiltScene& s, std::size_t body, double from, double until) {
    Simulation& sim = *s.simulation;
    while (sim.time() < from - 1e-9) sim.step(from);
    s.rigid->restartAverages();
    Averages a;
    const Vec3d v0 = s.rigid->states()[body].linearVelocity;
    while (sim.time() < until - 1e-9) {
        sim.step(until);
        a.position += s.rigid->states()[body].centreOfMass * sim.dt();
        a.time += sim.dt();
    }
    a.force = s.rigid->states()[body].meanFluidForce;
    a.position /= a.time;
    a.velocityChange = s.rigid->states()[body].linearVelocity - v0;
    return a;
}

// Newton's second law for a free body over the averaging window, as a fraction of its weight:
// (mean fluid force − weight − m Δv / T) / weight. Zero but for round-off when nothing but the fluid and
// gravity acts on it (no contact): the force the coupling reports is the force Bullet applied.
double newtonResidual(const BodyState& st, const Averages& a) {
    const double weight = st.mass * g;
    return (a.force.y() - weight - st.mass * a.velocityChange.y() / a.time) / weight;
}

// Fluid area per particle (m², unit depth) as the simulation counts it.
double fluidArea(const Simulation& sim) { return sim.fluid().size() * double(sim.particleVolume()); }

}  // namespace

// A box held under water feels ρ g V upwards (Archimedes; the fluid is at rest around it).
TEST(RigidCoupling, SubmergedFixedBoxFeelsArchimedesForce2d) {
    Json scene = tank2d(1.0, 1.0, 0.6, 1.0);
    scene["rigid_bodies"] = Json::array({box("block", "static", 0.5, 0.3, 0.2, 0.1)});
    BuiltScene s = test::buildFromJson(scene);
    ASSERT_NE(s.rigid, nullptr);
    EXPECT_GT(s.removedInsideBodies, 0u);
    const Averages a = settle(s, 0, 1.0, 2.0);
    const double expected = rho0 * g * 0.2 * 0.1;
    const double ratio = a.force.y() / expected;
    // physical: the discretisation error is +0.6 to +1.0 % at r = 1 cm (three builds), +0.11 % at r = 5 mm.
    EXPECT_NEAR(ratio, 1.0, 0.015) << a.force.transpose();
    // regression pin: measured 1.00609 on Release, spread 0.0041 across builds.
    expectPinned("archimedes2d.ratio", ratio, 1.00609, 0.0082);
    // physical: zero by the scene's symmetry; the residue is the settling flow's (|Fx| ≤ 1.9e-3 of ρ g V measured
    // in three builds, 4.4e-3 in an AVX2 build, whose column settled into another packing).
    measured("archimedes2d.sideways", a.force.x() / expected);
    EXPECT_LT(std::abs(a.force.x() / expected), 0.009);
}

// A body that closes one side of a tank carries the hydrostatic wall load ρ g H² / 2 per metre of width.
TEST(RigidCoupling, StaticWallCarriesHydrostaticLoad2d) {
    const double H = 0.5;
    Json scene = tank2d(1.0, 1.0, H, 0.8);
    scene["rigid_bodies"] = Json::array({box("wall", "static", 0.9, 0.5, 0.2, 1.0)});
    BuiltScene s = test::buildFromJson(scene);
    const Averages a = settle(s, 0, 1.0, 2.0);
    // The water depth the lattice actually holds (particles removed next to the body lower it a little).
    const double depth = fluidArea(*s.simulation) / 0.8;
    const double expected = 0.5 * rho0 * g * depth * depth;
    const double ratio = a.force.x() / expected;
    // physical: −0.14 to −0.27 % at r = 1 cm (three builds), −0.20 % at r = 5 mm; about twice the largest.
    EXPECT_NEAR(ratio, 1.0, 0.006) << a.force.transpose() << " expected " << expected;
    // regression pin: measured 0.99733 on Release, spread 0.0013 across builds.
    expectPinned("wall2d.ratio", ratio, 0.99733, 0.0027);
}

// A box of half the water's density (width/height 1.5, upright-stable) floats at draft h ρ_b/ρ_f.
// The draft is measured against the water level that the particle count and the displaced area give.
TEST(RigidCoupling, FloatingBoxSettlesAtArchimedesDraft2d) {
    const double w = 0.3, h = 0.2, W = 1.0;
    Json scene = tank2d(W, 0.8, 0.4, W);
    Json b = box("float", "dynamic", 0.5, 0.45, w, h);
    b["density"] = 500;
    scene["rigid_bodies"] = Json::array({b});
    BuiltScene s = test::buildFromJson(scene);
    const Averages a = settle(s, 0, 3.0, 5.0);
    // level = A/W + d w/W and bottom = y − h/2, with d = level − bottom.
    const double A = fluidArea(*s.simulation);
    const double draft = (A / W - a.position.y() + h / 2) / (1 - w / W);
    const BodyState& st = s.rigid->states()[0];
    // physical: +1.1 to +1.4 % of h at r = 1 cm (three builds), +1.1 % at r = 5 mm (the level from the particle
    // count carries its own error); about twice the largest.
    EXPECT_NEAR(draft / h, 0.5, 0.03) << "centre y " << a.position.y();
    // regression pin: measured 0.51295 on Release, spread 0.0029 across builds.
    expectPinned("float2d.draft_over_h", draft / h, 0.51295, 0.0057);
    // round-off: Newton's second law in Bullet's single precision (measured −4.1e-8 of the weight on all three):
    // the fluid force the coupling reports is the force that moved the body.
    measured("float2d.newton_residual", newtonResidual(st, a));
    EXPECT_LT(std::abs(newtonResidual(st, a)), kNewtonTolerance);
    // physical: floating at rest, the buoyancy balances the weight but for m Δv / T, the body's mean acceleration
    // over the 2 s (measured within 8.5e-4 of its weight); about twice that.
    measured("float2d.force_over_weight", a.force.y() / (st.mass * g));
    EXPECT_NEAR(a.force.y() / (st.mass * g), 1.0, 0.002);

    // No fluid particle deeper than r inside the body.
    const Eigen::Matrix3d R = st.orientation.toRotationMatrix();
    const auto& x = s.simulation->fluid().get<Vec3>("x");
    const double r = s.simulation->settings().particleRadius;
    std::size_t inside = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        const Vec3d q = R.transpose() * (x[i].cast<double>() - st.centreOfMass);
        if (std::abs(q.x()) < w / 2 - r && std::abs(q.y()) < h / 2 - r) ++inside;
    }
    EXPECT_EQ(inside, 0u);
    const Diagnostics d = s.simulation->diagnostics();
    EXPECT_EQ(d.nonFinite, 0u);
    EXPECT_EQ(d.outsideDomain, 0u);
}

// Resting on a floor or on another body, a heavy box keeps a film of fluid particles under it: the
// film cannot drain through a gap thinner than a particle, and the incompressible solve carries part of
// the weight through it. "At rest" is judged over the last 0.5 s: the height range, tilt and mean speed.
// Before the pressure solve treated bodies implicitly (dfsph.h), the stacked pair below was kicked
// apart by the film between them.
struct RestCheck {
    double meanY = 0, rangeY = 0, maxTiltDeg = 0, meanSpeed = 0;
};
RestCheck watchRest(BuiltScene& s, std::size_t body, double from, double until) {
    Simulation& sim = *s.simulation;
    while (sim.time() < from - 1e-9) sim.step(from);
    RestCheck c;
    double lo = 1e9, hi = -1e9, sum = 0, t = 0;
    while (sim.time() < until - 1e-9) {
        sim.step(until);
        const BodyState& st = s.rigid->states()[body];
        const double y = st.centreOfMass.y();
        lo = std::min(lo, y), hi = std::max(hi, y);
        sum += y * sim.dt(), t += sim.dt();
        c.meanSpeed += st.linearVelocity.norm() * sim.dt();
        const Eigen::Matrix3d R = st.orientation.toRotationMatrix();
        c.maxTiltDeg = std::max(c.maxTiltDeg, std::acos(std::clamp(R(1, 1), -1.0, 1.0)) * 180 / M_PI);
    }
    c.meanY = sum / t;
    c.meanSpeed /= t;
    c.rangeY = hi - lo;
    return c;
}

// physical: a body at rest keeps its height within 1e-3 r and its tilt within 0.01°, and creeps on its film
// slower than `maxMeanSpeed` (m/s); the measured values are printed under `key`.
void expectAtRest(const std::string& key, const RestCheck& c, double r, double maxMeanSpeed) {
    measured(key + ".range_over_r", c.rangeY / r);
    EXPECT_LT(c.rangeY, 1e-3 * r) << key;
    measured(key + ".tilt_deg", c.maxTiltDeg);
    EXPECT_LT(c.maxTiltDeg, 0.01) << key;
    measured(key + ".mean_speed", c.meanSpeed);
    EXPECT_LT(c.meanSpeed, maxMeanSpeed) << key;
}

// A 2 ρ0 box sinks and comes to rest on Bullet's contact one particle diameter above the floor
// (simulation.rigid_contact_gap: the fluid cannot resolve a thinner film), so the water under it carries only
// its buoyancy and the contact the rest of its weight.
TEST(RigidCoupling, HeavyBoxRestsOnBulletContactOneParticleDiameterAboveTheFloor2d) {
    const double h = 0.1, w = 0.15, r = 0.01;
    Json scene = tank2d(1.0, 0.8, 0.4, 1.0, r);
    Json b = box("sinker", "dynamic", 0.5, 0.25, w, h);
    b["density"] = 2000;
    scene["rigid_bodies"] = Json::array({b});
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    while (sim.time() < 2.0) sim.step(2.0);
    s.rigid->restartAverages();
    const RestCheck c = watchRest(s, 0, 2.0, 2.5);
    const double buoyancy = rho0 * g * w * h;  // N per metre of depth
    const double fluidUp = s.rigid->states()[0].meanFluidForce.y();
    // physical (by construction): Bullet's contact holds the box at the contact gap 2r (measured 2r + 4e-8 r to
    // 9e-8 r); the bound is three float ulps of the height (7.5e-7 r each), so a change of the gap or of the
    // contact's softness fails.
    expectPinned("heavy2d.gap_over_r", (c.meanY - h / 2) / r, 2.0, 2e-6);
    // physical: at rest, the height varies by less than 1e-3 r and the tilt by less than 0.01° over the 0.5 s.
    // Measured: 1–2 float ulps of the height (7.5e-7 r each) and 1 ulp of the orientation (4e-6°) on all three
    // builds, but not reproducible at that level: a 1 % change of the XSPH reaction gives 2.3e-5 r and 1.5e-4°, so
    // the resolution is not pinned. The mean speed is the film's creep, measured 2.0e-4 to 8.8e-4 m/s; about twice
    // the largest.
    expectAtRest("heavy2d", c, r, 2e-3);
    // The fluid's force: the film under the box (one particle thick) carries the water's pressure to it, so
    // the force is Archimedes' if the film's pressure is hydrostatic. What the film holds is not reproducible:
    // 1.05 ρ0 g V on Release, 0.74 on -O2, 0.99 without -march=native (a film at 101 %, 93 % and 100 % of the
    // hydrostatic pressure under the box), so the force is not pinned. physical: the mean pressure under the box,
    // (F + p_top w) / w against ρ0 g times the depth of its bottom (the sides carry no vertical pressure), is
    // hydrostatic within 15 % (about twice the spread, 8 %), and F stays below the weight 2 ρ0 g V (the contact,
    // not the fluid, holds the box).
    const double level = (fluidArea(sim) + w * h) / 1.0;  // the water line over the 1 m tank, box submerged
    const double bottomDepth = level - (c.meanY - h / 2), topDepth = level - (c.meanY + h / 2);
    const double filmPressure = (fluidUp + rho0 * g * topDepth * w) / (rho0 * g * bottomDepth * w);
    measured("heavy2d.fluid_over_buoyancy", fluidUp / buoyancy);
    measured("heavy2d.film_pressure_over_hydrostatic", filmPressure);
    EXPECT_NEAR(filmPressure, 1.0, 0.15);
    EXPECT_LT(fluidUp, 2.0 * buoyancy);
    EXPECT_EQ(sim.diagnostics().nonFinite, 0u);
}

// Two heavy boxes placed one above the other sink, stack and come to rest.
TEST(RigidCoupling, StackedBodiesComeToRest2d) {
    const double h = 0.08, r = 0.01;
    Json scene = tank2d(1.0, 0.8, 0.4, 1.0, r);
    Json lower = box("lower", "dynamic", 0.5, 0.2, 0.2, h), upper = box("upper", "dynamic", 0.5, 0.32, 0.12, h);
    lower["density"] = 2500;
    upper["density"] = 2500;
    scene["rigid_bodies"] = Json::array({lower, upper});
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    while (sim.time() < 2.0) sim.step(2.0);
    const double lowerY = s.rigid->states()[0].centreOfMass.y();
    const RestCheck top = watchRest(s, 1, 2.0, 2.5);
    // physical (by construction): each box rests on Bullet's contact, the gap 2r above the floor and above the
    // lower box; the stack's contacts give by up to 7.3e-5 r (lower) and 3.9e-4 r (upper) measured across
    // builds; twice the largest.
    expectPinned("stacked2d.lower_gap_over_r", (lowerY - h / 2) / r, 2.0, 1.5e-4);
    expectPinned("stacked2d.top_gap_over_r", (top.meanY - lowerY - h) / r, 2.0, 8e-4);
    // physical: at rest, as for the single box (range < 1e-3 r, tilt < 0.01°); the upper box creeps on its film
    // more (measured range ≤ 1.9e-4 r, tilt ≤ 1.9e-3°, mean speed ≤ 1.4e-3 m/s across builds); the speed bound is
    // about twice the largest.
    expectAtRest("stacked2d", top, r, 3e-3);
}

// Momentum exchange. Zero gravity, no walls: a 1000 kg/m³ box (0.1 m square, 10 kg/m) pushed at 1 m/s into
// fluid. Every fluid–body term is a pair force whose reaction the body receives (fluid/boundary_reactions.h),
// so fluid + body momentum stays what it was, for each effect that reports reactions: pressure (both DFSPH
// solves), XSPH, viscosity ν Δv, and the micropolar model's linear transfer and its ν Δv.
//
// The fluid–fluid terms of XSPH and of the SPH Laplacian weigh pairs by m/ρ_j, which is not antisymmetric
// where densities differ (a free surface): in a block of fluid they change the momentum by themselves
// (measured 3.3e-3 (XSPH) and 6.1e-3 (viscosity) of the body's momentum change), which would hide an error of
// the reactions. Those effects are therefore checked on a cloud of single particles that never come within
// a kernel support of each other (the test counts the fluid pairs: zero), so that every momentum change of the
// fluid is one of a fluid–body pair. Pressure and the micropolar transfer (its symmetric curl is antisymmetric
// in the pair) are checked in a block.
//
// round-off: the drift is the single-precision rounding of the fluid's velocities and of Bullet's body velocity,
// ~2e-7 kg m/s a step (measured per step), a random walk over the 60–150 steps: measured at most 1.8e-7 of
// |P(0)| = 10 kg m/s over the six runs and three builds; kMomentumTolerance is 4e-7. A wrong reaction drifts by
// its error times the share of the body's momentum change (printed) it carries.
namespace {

struct MomentumRun {
    double drift = 0;       // |P(t) − P(0)|, fluid + body, kg m/s per metre
    double initial = 0;     // |P(0)|
    double bodyChange = 0;  // |m Δv| of the body
    std::size_t fluidPairs = 0;  // fluid–fluid neighbor pairs, summed over the steps
};

Json singleParticleBlock(double x, double y, double r) { return {{"min", {x - r, y - r}}, {"max", {x + r, y + r}}}; }

enum class Fluid { Block, Cloud };

// Runs the push to 0.3 s with `effects` on (`spin`: the body's initial angular velocity, rad/s).
MomentumRun pushIntoFluid(const Json& effects, Fluid fluid, double spin = 0) {
    const double r = 0.01, until = 0.3;
    Json scene;
    scene["name"] = "momentum";
    scene["simulation"] = {{"dimension", 2}, {"particle_radius", r},
                           {"domain", {{"min", {-1.0, -1.0}}, {"max", {2.0, 2.0}}}}};
    if (fluid == Fluid::Cloud) {
        // One particle in the body's path and two rows of three beside it, 1.5 r off its faces (within reach of
        // its samples), 0.15 m apart: more than the 4 r support even after the body has dragged them along.
        Json blocks = Json::array({singleParticleBlock(0.3, 0.2, r)});
        for (double x : {0.3, 0.45, 0.6}) {
            blocks.push_back(singleParticleBlock(x, 0.25 + 1.5 * r, r));
            blocks.push_back(singleParticleBlock(x, 0.15 - 1.5 * r, r));
        }
        scene["fluid"]["blocks"] = blocks;
    } else {
        scene["fluid"]["blocks"] = Json::array({{{"min", {0.3, 0.0}}, {"max", {0.7, 0.4}}}});
    }
    scene["effects"] = effects;
    Json b = box("pusher", "dynamic", 0.15, 0.2, 0.1, 0.1);
    b["density"] = 1000;
    b["velocity"] = {1.0, 0.0};
    if (spin != 0) b["angular_velocity"] = {0.0, 0.0, spin};
    scene["rigid_bodies"] = Json::array({b});
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    const BodyState& st = s.rigid->states()[0];
    auto total = [&] { return Vec3d(sim.diagnostics().linearMomentum + st.mass * st.linearVelocity); };
    const Vec3d p0 = total(), body0 = st.mass * st.linearVelocity;
    MomentumRun m;
    while (sim.time() < until - 1e-9) {
        sim.step(until);
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) m.fluidPairs += sim.fluidNeighbors().count(i);
    }
    m.drift = (total() - p0).norm();
    m.initial = p0.norm();
    m.bodyChange = (st.mass * st.linearVelocity - body0).norm();
    return m;
}

void expectConserved(const std::string& key, const MomentumRun& m, bool cloud) {
    std::printf("measured: %s: drift %.3e kg m/s = %.3e of P0, %.3e of the body's change %.4f kg m/s; fluid pairs %zu\n",
                key.c_str(), m.drift, m.drift / m.initial, m.drift / m.bodyChange, m.bodyChange, m.fluidPairs);
    measured(key + ".drift_over_p0", m.drift / m.initial);
    EXPECT_GT(m.bodyChange, 0.05 * m.initial) << key << ": the fluid really slowed the body down";
    EXPECT_LT(m.drift, kMomentumTolerance * m.initial) << key;
    if (cloud) {
        EXPECT_EQ(m.fluidPairs, 0u) << key << ": the cloud's particles must stay out of each other's reach";
    }
}

}  // namespace

TEST(RigidCoupling, FluidAndBodyMomentumIsConservedWithoutGravity2d) {
    expectConserved("momentum.pressure", pushIntoFluid(Json::object(), Fluid::Block), false);
}

TEST(RigidCoupling, FluidAndBodyMomentumIsConservedWithXsphOnBodies2d) {
    expectConserved("momentum.xsph", pushIntoFluid({{"xsph", {{"epsilon", 0.1}}}}, Fluid::Cloud), true);
}

TEST(RigidCoupling, FluidAndBodyMomentumIsConservedWithViscosityOnBodies2d) {
    expectConserved("momentum.viscosity", pushIntoFluid({{"viscosity", {{"nu", 0.01}}}}, Fluid::Cloud), true);
    // The micropolar model's own ν Δv (transfer off: that part is the next test's).
    expectConserved("momentum.micropolar_viscosity",
                    pushIntoFluid({{"micropolar", {{"transfer", 0.0}, {"viscosity", 0.01}}}}, Fluid::Cloud), true);
}

// The linear transfer −ρ0 (ν + ν_t) ∇×ω on bodies, in both modes: bounded (the reactions collected apart and
// handed on scaled by the step's s, BoundaryReactions::addScaled) and paper (straight to the bodies). The body
// spins at 20 rad/s, so its samples' Ω enters the curl.
TEST(RigidCoupling, FluidAndBodyMomentumIsConservedWithMicropolarOnBodies2d) {
    expectConserved("momentum.micropolar_bounded", pushIntoFluid({{"micropolar", {{"transfer", 0.1}}}}, Fluid::Block, 20.0),
                    false);
    expectConserved("momentum.micropolar_paper",
                    pushIntoFluid({{"micropolar", {{"transfer", 0.05}, {"mode", "paper"}}}}, Fluid::Block, 20.0), false);
}

// A motor-driven paddle against the water, which brakes it: the fluid torque opposes the rotation and the
// motor supplies the opposite. The speed itself is not checked: a velocity-driven hinge motor below its torque
// limit holds its target by construction (Bullet's motor constraint sets it each step). What can fail is the
// balance: at that steady speed the motor's torque is minus the fluid's torque the coupling handed to Bullet,
// and the motor must not be at its limit (it would then be a free rotor, not at its speed).
//
// The torque is pinned over the start, [0, 0.1] s, where the paddle, started at its speed in still water,
// accelerates the water around it: that is reproducible across builds (0.2 %). Later the wake is chaotic:
// the mean over [0.5, 1] s differs by 12 % between the three builds and by as much when only the frame times
// change, so it is not pinned.
TEST(RigidCoupling, MotorPaddleTorqueBalancesTheFluidTorque2d) {
    Json scene = tank2d(1.0, 1.0, 0.8, 1.0);
    Json p = box("paddle", "motor", 0.5, 0.4, 0.3, 0.05);
    p["density"] = 1000;
    p["motor"] = {{"rpm", 60.0}, {"max_torque", 1000.0}};
    scene["rigid_bodies"] = Json::array({p});
    BuiltScene s = test::buildFromJson(scene);
    const BodyState& st = s.rigid->states()[0];
    settle(s, 0, 0.0, 0.1);
    // regression pin: measured 34.033 N m/m on Release, spread 0.062 across builds.
    expectPinned("paddle2d.startup_torque", -st.meanFluidTorque.z(), 34.033, 0.13);  // N m per metre
    settle(s, 0, 0.5, 1.0);
    measured("paddle2d.torque", -st.meanFluidTorque.z());
    EXPECT_LT(st.meanFluidTorque.z(), 0);
    // round-off: the axial torques sum to I Δω / T = 0 at constant speed, up to Bullet's single precision
    // (measured ≤ 2.6e-7 of the torque).
    measured("paddle2d.balance", (st.meanMotorTorque + st.meanFluidTorque.z()) / st.meanMotorTorque);
    EXPECT_NEAR(st.meanMotorTorque + st.meanFluidTorque.z(), 0, kMotorBalanceTolerance * st.meanMotorTorque);
    EXPECT_LT(st.meanMotorTorque, 0.5 * 1000.0);  // physical: below its limit, so it was held at its speed
    // round-off: the hinge holds the centre (Bullet's single precision at 0.4 m is 3e-8 m; measured 6e-9 m).
    EXPECT_NEAR((st.centreOfMass - Vec3d(0.5, 0.4, 0)).norm(), 0, 1e-6);
}

TEST(RigidCoupling, SceneWithoutBodiesBuildsNoBulletWorld) {
    BuiltScene s = test::buildFromJson(tank2d(1.0, 1.0, 0.3, 1.0));
    EXPECT_EQ(s.rigid, nullptr);
    EXPECT_EQ(s.simulation->boundaryReactions(), nullptr);
    for (const auto& e : s.simulation->effects()) EXPECT_NE(e->name(), "rigid bodies");
}

TEST(RigidCoupling, DynamicBodyWithoutMassOrDensityIsASceneError) {
    Json scene = tank2d(1.0, 1.0, 0.3, 1.0);
    scene["rigid_bodies"] = Json::array({box("b", "dynamic", 0.5, 0.5, 0.1, 0.1)});
    try {
        test::buildFromJson(scene);
        FAIL();
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("rigid_bodies[0]: a dynamic body needs exactly one of density"), std::string::npos)
            << e.what();
    }
}

namespace {

Json tank3d(double size, double waterDepth, double r) {
    Json s;
    s["name"] = "coupling_test_3d";
    s["simulation"] = {{"dimension", 3}, {"particle_radius", r}, {"time_step", {{"max", 0.004}}}};
    s["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0, 0.0}}, {"max", {size, waterDepth, size}}}});
    s["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0, 0.0}}, {"max", {size, size, size}}}});
    s["effects"]["gravity"] = {{"g", {0.0, -g, 0.0}}};
    s["effects"]["xsph"] = {{"epsilon", 0.1}};
    return s;
}

}  // namespace

// 3D: a box held under water feels ρ g V upwards. A box only 6 r tall gets −12 % at r = 0.02 m: when the inset
// sample layers of opposite faces are closer than the kernel support, they share ψ and push less. Bodies should
// be ≳ 8 r thick; this one is 10 r tall.
TEST(RigidCoupling, SubmergedFixedBoxFeelsArchimedesForce3d) {
    Json scene = tank3d(0.6, 0.4, 0.02);
    scene["rigid_bodies"] = Json::array({{{"name", "block"}, {"shape", "box"}, {"position", {0.3, 0.2, 0.3}},
                                          {"size", {0.24, 0.2, 0.24}}}});
    BuiltScene s = test::buildFromJson(scene);
    const Averages a = settle(s, 0, 1.0, 1.5);
    const double expected = rho0 * g * 0.24 * 0.2 * 0.24;
    const double ratio = a.force.y() / expected;
    // physical: −0.04 % at r = 2 cm but −3.4 % at r = 1 cm (not monotone in r): the discretisation error in 3D
    // is a few %, and 5 % holds at both.
    EXPECT_NEAR(ratio, 1.0, 0.05);
    // regression pin: measured 0.99955 on Release, spread 0.0048 across builds (+0.43 % without -march=native).
    expectPinned("archimedes3d.ratio", ratio, 0.99955, 0.0097);
}

// 3D, through assimp: a sphere of half the water's density, loaded from an OBJ file, floats with its
// centre on the water line (by symmetry the submerged half displaces half its volume).
TEST(RigidCoupling, HalfDensitySphereMeshFloatsHalfSubmerged3d) {
    const std::string path = test::scratchPath("float_sphere.obj").string();
    writeObj(makeSphereMesh(0.1, 3), path);
    const double W = 0.6, r = 0.02, R = 0.1;
    Json scene = tank3d(W, 0.3, r);
    scene["rigid_bodies"] = Json::array({{{"name", "ball"}, {"shape", "mesh"}, {"mesh", path}, {"type", "dynamic"},
                                          {"density", 500.0}, {"position", {0.3, 0.35, 0.3}}}});
    BuiltScene s = test::buildFromJson(scene);
    std::remove(path.c_str());
    const Averages a = settle(s, 0, 2.0, 3.0);
    const BodyState& st = s.rigid->states()[0];
    const double V = st.volume;
    // Water level: fluid volume plus the displaced half sphere, over the tank's floor area.
    const double level = (s.simulation->fluid().size() * double(s.simulation->particleVolume()) + 0.5 * V) / (W * W);
    const double offset = (a.position.y() - level) / (2 * R);
    // physical: the centre sits 5.0 to 5.3 % of the diameter (1 cm, half a particle) below the estimated level at
    // r = 2 cm (three builds; the sphere is 5 r across); about twice that.
    EXPECT_NEAR(offset, 0, 0.1);
    // regression pin: measured −0.05289 on Release, spread 0.0026 across builds.
    expectPinned("sphere3d.centre_below_level_over_diameter", offset, -0.05289, 0.0053);
    // round-off: Newton's second law in Bullet (measured 1.02e-7 to 1.06e-7 of the weight).
    measured("sphere3d.newton_residual", newtonResidual(st, a));
    EXPECT_LT(std::abs(newtonResidual(st, a)), kNewtonTolerance);
    // physical: at rest, the buoyancy balances the weight but for m Δv / T (measured within 9.3e-4 of it); about
    // twice that, as for the 2D box.
    measured("sphere3d.force_over_weight", a.force.y() / (st.mass * g));
    EXPECT_NEAR(a.force.y() / (st.mass * g), 1.0, 0.002);
}

// A 3-blade propeller (our generated mesh, through assimp) on a motor at 150 RPM about +y in a tank whose floor
// and sides are static bodies, so that every force on the water but gravity is measured: the water brakes the
// propeller (fluid torque against the rotation, the motor supplies it) and, by its pitch, it screws towards +y
// (thrust +y) while pushing the water down, from t = 0.5 s to 1 s.
//
// Torque and thrust are regression pins. Beside them, Newton's third law as the physical cross-check: the
// water's momentum changes at gravity's rate less the forces it exerts on the propeller and on the walls,
// so the thrust the propeller reports is what the water passed on to the floor; and its angular momentum about
// the axis changes at the propeller's torque less the walls'. Both hold but for XSPH: its fluid–fluid terms
// do not conserve momentum where densities differ (the free surface), and its pair forces are not central
// (angular momentum); the tolerances come from that measured residual.
namespace {
std::string propellerMesh(const char* name) {
    const std::string path = test::scratchPath(name).string();
    PropellerSettings ps;
    ps.diameter = 0.3, ps.pitch = 0.25, ps.chord = 0.08, ps.thickness = 0.03, ps.hubRadius = 0.04;
    writeObj(makePropellerMesh(ps), path);
    return path;
}
}  // namespace

TEST(RigidCoupling, PropellerAt150RpmBrakesAndThrustsAlongItsPitch3d) {
    const std::string path = propellerMesh("test_propeller.obj");
    const double r = 0.015, L = 0.8, t = 0.12;  // tank edge and wall thickness (8 r), m
    Json scene = tank3d(L, 0.5, r);
    scene.erase("boundaries");
    scene["simulation"]["domain"] = {{"min", {-0.3, -0.3, -0.3}}, {"max", {1.1, 1.1, 1.1}}};
    auto wall = [](const char* name, const Vec3d& c, const Vec3d& size) {
        return Json{{"name", name}, {"shape", "box"}, {"type", "static"}, {"position", {c.x(), c.y(), c.z()}},
                    {"size", {size.x(), size.y(), size.z()}}};
    };
    Json bodies = Json::array({{{"name", "propeller"}, {"shape", "mesh"}, {"mesh", path}, {"type", "motor"},
                                {"density", 1000.0}, {"position", {0.4, 0.25, 0.4}}, {"surface_offset", 0.0},
                                {"motor", {{"axis", {0, 1, 0}}, {"rpm", 150.0}, {"max_torque", 50.0}}}}});
    bodies.push_back(wall("floor", {L / 2, -t / 2, L / 2}, {L + 2 * t, t, L + 2 * t}));
    bodies.push_back(wall("x0", {-t / 2, L / 2, L / 2}, {t, L, L + 2 * t}));
    bodies.push_back(wall("x1", {L + t / 2, L / 2, L / 2}, {t, L, L + 2 * t}));
    bodies.push_back(wall("z0", {L / 2, L / 2, -t / 2}, {L, L, t}));
    bodies.push_back(wall("z1", {L / 2, L / 2, L + t / 2}, {L, L, t}));
    scene["rigid_bodies"] = bodies;
    BuiltScene s = test::buildFromJson(scene);
    std::remove(path.c_str());
    Simulation& sim = *s.simulation;

    const std::vector<BodyState>& st = s.rigid->states();
    const BodyState& prop = st[0];
    // The start, [0, 0.1] s: the propeller, started at its speed in still water, sets the water around it
    // moving; reproducible across builds. regression pins: measured 10.53275 N m and 31.6858 N on Release,
    // spreads 0.0037 N m and 0.19 N across four builds (an AVX2 build reads 10.53645 N m and 31.4947 N).
    settle(s, 0, 0.0, 0.1);
    expectPinned("propeller3d.startup_torque", -prop.meanFluidTorque.y(), 10.53275, 0.0075);
    expectPinned("propeller3d.startup_thrust", prop.meanFluidForce.y() - rho0 * g * prop.volume, 31.6858,
                 0.38);

    const double t0 = 0.5, t1 = 1.0, T = t1 - t0;
    while (sim.time() < t0 - 1e-9) sim.step(t0);
    s.rigid->restartAverages();
    const Vec3d pivot = prop.centreOfMass, axis(0, 1, 0);
    auto angularMomentum = [&] {  // the water's, about the propeller's axis
        const auto& x = sim.fluid().get<Vec3>("x");
        const auto& v = sim.fluid().get<Vec3>("v");
        double sum = 0;
        for (std::size_t i = 0; i < x.size(); ++i) sum += axis.dot((x[i].cast<double>() - pivot).cross(v[i].cast<double>()));
        return double(sim.particleMass()) * sum;
    };
    const Vec3d P0 = sim.diagnostics().linearMomentum;
    const double L0 = angularMomentum();
    while (sim.time() < t1 - 1e-9) sim.step(t1);
    const Vec3d dPdt = (sim.diagnostics().linearMomentum - P0) / T;
    const double dLdt = (angularMomentum() - L0) / T;

    Vec3d wallForce = Vec3d::Zero();  // the water's force on the walls, N
    double wallTorque = 0;            // and its torque about the axis, N m
    for (std::size_t k = 1; k < st.size(); ++k) {
        wallForce += st[k].meanFluidForce;
        wallTorque += axis.dot(st[k].meanFluidTorque + (st[k].centreOfMass - pivot).cross(st[k].meanFluidForce));
    }
    const double torque = -prop.meanFluidTorque.y();                       // N m, braking
    const double thrust = prop.meanFluidForce.y() - rho0 * g * prop.volume;  // N: the fluid force less the buoyancy
    EXPECT_GT(torque, 0);
    EXPECT_GT(thrust, 0);
    // regression pins: measured 6.888 N m and 26.057 N on Release, spreads 0.19 N m (2.7 %) and 0.43 N (1.6 %)
    // across four builds (an AVX2 build reads 6.766 N m and 26.484 N): the wake is unsteady.
    expectPinned("propeller3d.torque", torque, 6.888, 0.38);
    expectPinned("propeller3d.thrust", thrust, 26.057, 0.86);

    // Newton's third law (physical cross-check). The residuals are XSPH's (see above): measured 0.07 to 0.16 % of
    // the thrust (linear) and 3.41 to 3.44 % of the torque (angular) across builds; bounds twice the largest.
    const double M = sim.fluid().size() * double(sim.particleMass());
    const Vec3d linearResidual = dPdt - (Vec3d(0, -M * g, 0) - wallForce - prop.meanFluidForce);
    measured("propeller3d.floor_load_beyond_weight", -wallForce.y() - M * g);  // N: thrust + buoyancy − dP/dt
    measured("propeller3d.linear_residual_over_thrust", linearResidual.norm() / thrust);
    EXPECT_LT(linearResidual.norm(), 0.0032 * thrust);
    const double angularResidual = dLdt - (torque - wallTorque);
    measured("propeller3d.angular_residual_over_torque", angularResidual / torque);
    EXPECT_LT(std::abs(angularResidual), 0.07 * torque);

    // round-off: the motor supplies what the fluid takes at constant speed (measured ≤ 2.0e-7 of the torque), and
    // it is below its limit, so it held its speed (as for the paddle).
    measured("propeller3d.motor_balance", (prop.meanMotorTorque - torque) / torque);
    EXPECT_NEAR(prop.meanMotorTorque, torque, kMotorBalanceTolerance * torque);
    EXPECT_LT(prop.meanMotorTorque, 0.5 * 50.0);
    EXPECT_EQ(sim.diagnostics().nonFinite, 0u);
}

// A kinematic body follows its keyframed path (linear between keys, held after the last) and moves the
// fluid it passes through; the samples move with it.
TEST(RigidCoupling, KinematicBodyFollowsItsPath2d) {
    Json scene = tank2d(1.0, 0.8, 0.3, 1.0);
    Json b = box("plough", "kinematic", 0.2, 0.2, 0.06, 0.2);
    b["path"] = Json::array({{{"time", 0.0}, {"position", {0.2, 0.2}}}, {{"time", 0.4}, {"position", {0.6, 0.2}}}});
    scene["rigid_bodies"] = Json::array({b});
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    // round-off: the path is interpolated in double at the step's end time, which lands on 0.2 s and 0.6 s
    // (measured: 0 and 1e-16 on Release).
    while (sim.time() < 0.2 - 1e-9) sim.step(0.2);
    EXPECT_NEAR(s.rigid->states()[0].centreOfMass.x(), 0.4, 1e-12);
    EXPECT_NEAR(s.rigid->states()[0].linearVelocity.x(), 1.0, 1e-12);
    EXPECT_LT(s.rigid->states()[0].meanFluidForce.x(), 0.0);
    while (sim.time() < 0.6 - 1e-9) sim.step(0.6);
    EXPECT_NEAR(s.rigid->states()[0].centreOfMass.x(), 0.6, 1e-12);
    EXPECT_NEAR(s.rigid->states()[0].linearVelocity.norm(), 0.0, 1e-12);
    // The samples sit where the body is. round-off: their positions are single precision (ulp 6e-8 m at 0.6 m;
    // the mean's error measured 2.4e-8 m).
    const auto& xb = sim.boundary().get<Vec3>("x");
    double meanX = 0;
    for (std::size_t k = sim.movingBoundaryBegin(); k < xb.size(); ++k) meanX += xb[k].x();
    meanX /= double(xb.size() - sim.movingBoundaryBegin());
    EXPECT_NEAR(meanX, 0.6, 2e-7);
    EXPECT_EQ(sim.diagnostics().nonFinite, 0u);
}

// A static plane (a sheet, here a shelf across the tank) carries the water resting on it: the fluid's
// vertical force on it is the weight of the water above it (the water column on the shelf only).
TEST(RigidCoupling, StaticPlaneCarriesTheWaterAboveIt2d) {
    Json scene = tank2d(1.0, 1.0, 0.0, 1.0);
    scene["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.3}}, {"max", {1.0, 0.5}}}});
    scene["rigid_bodies"] = Json::array({{{"name", "shelf"}, {"shape", "plane"}, {"size", {1.2, 0.0}}, {"position", {0.5, 0.29}}}});
    BuiltScene s = test::buildFromJson(scene);
    const Averages a = settle(s, 0, 1.0, 1.5);
    const double weight = fluidArea(*s.simulation) * rho0 * g;
    const double ratio = -a.force.y() / weight;  // pushed down
    // physical: +0.48 to +0.57 % at r = 1 cm (three builds), +0.33 % at r = 5 mm; about twice the largest.
    EXPECT_NEAR(ratio, 1.0, 0.012);
    // regression pin: measured 1.00549 on Release, spread 0.0009 across builds.
    expectPinned("shelf2d.ratio", ratio, 1.00549, 0.0019);
    EXPECT_EQ(s.simulation->diagnostics().outsideDomain, 0u);
}
