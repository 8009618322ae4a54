// Two-way rigid coupling: the forces the fluid exerts on bodies against hydrostatics and Archimedes,
// momentum exchange, and bodies that come to rest where physics says they should.
//
// The 2D scenes run at r = 0.01 m (a few thousand particles) so the suite stays fast; the tolerances are
// the (5 % on forces, 10 % of the height on drafts) and the measured values are in the comments.
#include "coupling/rigid_coupling.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

using namespace swirl;

namespace {

constexpr double g = 9.81, rho0 = 1000;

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
    Vec3d force{0, 0, 0};
    Vec3d position{0, 0, 0};
};

// Runs to `until` (s) and returns the body's fluid force and position averaged over [from, until].
Averages settle(BuiltScene& s, std::size_t body, double from, double until) {
    Simulation& sim = *s.simulation;
    while (sim.time() < from - 1e-9) sim.step(from);
    s.rigid->restartAverages();
    Averages a;
    double t = 0;
    while (sim.time() < until - 1e-9) {
        sim.step(until);
        a.position += s.rigid->states()[body].centreOfMass * sim.dt();
        t += sim.dt();
    }
    a.force = s.rigid->states()[body].meanFluidForce;
    a.position /= t;
    return a;
}

// Fluid area per particle (m², unit depth) as the simulation counts it.
double fluidArea(const Simulation& sim) { return sim.fluid().size() * double(sim.particleVolume()); }

}  // namespace

// A box held under water feels ρ g V upwards (Archimedes; the fluid is at rest around it). Measured:
// 196.1 N/m against 196.2 N/m.
TEST(RigidCoupling, SubmergedFixedBoxFeelsArchimedesForce2d) {
    Json scene = tank2d(1.0, 1.0, 0.6, 1.0);
    scene["rigid_bodies"] = Json::array({box("block", "static", 0.5, 0.3, 0.2, 0.1)});
    BuiltScene s = test::buildFromJson(scene);
    ASSERT_NE(s.rigid, nullptr);
    EXPECT_GT(s.removedInsideBodies, 0u);
    const Averages a = settle(s, 0, 1.0, 2.0);
    const double expected = rho0 * g * 0.2 * 0.1;
    std::printf("measured: vertical force %.2f N/m, rho g V = %.2f N/m\n", a.force.y(), expected);
    EXPECT_NEAR(a.force.y() / expected, 1.0, 0.05) << a.force.transpose();
    EXPECT_LT(std::abs(a.force.x()), 0.05 * expected);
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
    std::printf("measured: wall force %.2f N/m, rho g H^2 / 2 = %.2f N/m\n", a.force.x(), expected);
    EXPECT_NEAR(a.force.x() / expected, 1.0, 0.05) << a.force.transpose() << " expected " << expected;
}

// A box of half the water's density (width/height 1.5, upright-stable) floats at draft h ρ_b/ρ_f.
// The draft is measured against the water level that the particle count and the displaced area give.
// Measured: draft 0.0993 m against 0.1 m (0.4 % of h).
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
    std::printf("measured: draft %.4f m (Archimedes %.4f m), buoyancy %.2f N/m\n", draft, 0.5 * h, a.force.y());
    EXPECT_NEAR(draft, 0.5 * h, 0.1 * h) << "centre y " << a.position.y();
    EXPECT_NEAR(a.force.y(), 500 * w * h * g, 0.05 * 500 * w * h * g);  // buoyancy balances weight

    // No fluid particle deeper than r inside the body.
    const BodyState& st = s.rigid->states()[0];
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
// the weight through it. "At rest": over the last 0.5 s the body moves less than r, stays within
// h/2 + 3r of the floor (a film of at most 1.5 particles; measured 1.5 r) and tilts less than 5°.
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

// A 2 ρ0 box sinks and comes to rest on Bullet's contact one particle diameter above the floor
// (simulation.rigid_contact_gap: the fluid cannot resolve a thinner film), so the water under it carries only
// its buoyancy and the contact the rest of its weight. Measured: rest height h/2 + 2.000 r, fluid force 1.05 of
// ρ0 g V.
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
    std::printf("measured: rest height %.4f m (h/2 + 2r = %.3f), range %.2g m, tilt %.2f deg, mean speed %.3g m/s, "
                "fluid force %.1f N/m = %.3f of rho0 g V\n",
                c.meanY, h / 2 + 2 * r, c.rangeY, c.maxTiltDeg, c.meanSpeed, fluidUp, fluidUp / buoyancy);
    EXPECT_NEAR(c.meanY, h / 2 + 2 * r, 0.25 * r);
    EXPECT_LT(c.rangeY, r);
    EXPECT_LT(c.maxTiltDeg, 5.0);
    EXPECT_LT(c.meanSpeed, 0.02);  // m/s
    // Archimedes within the 5 % of the force tests, plus what the film under it adds: it does not carry the box.
    EXPECT_GT(fluidUp, 0.95 * buoyancy);
    EXPECT_LT(fluidUp, 1.25 * buoyancy);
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
    EXPECT_GE(lowerY, h / 2 - 0.5 * r);
    EXPECT_LE(lowerY, h / 2 + 3 * r);
    // On the lower box: one height above it, plus at most one more film.
    EXPECT_GE(top.meanY - lowerY, h - 0.5 * r);
    EXPECT_LE(top.meanY - lowerY, h + 3 * r);
    EXPECT_LT(top.rangeY, r);
    EXPECT_LT(top.maxTiltDeg, 5.0);
    EXPECT_LT(top.meanSpeed, 0.02);
}

// Zero gravity, no walls: a body pushed into a blob of fluid. Every fluid–body force is a pair force,
// so the fluid's and the body's momenta change by opposite amounts. Pressure only: the fluid–fluid
// terms of XSPH and the SPH Laplacian weigh pairs by m/ρ_j, which is not antisymmetric where densities
// differ (a free surface), so they would blur what this test checks.
TEST(RigidCoupling, FluidAndBodyMomentumIsConservedWithoutGravity2d) {
    Json scene;
    scene["name"] = "momentum";
    scene["simulation"] = {{"dimension", 2}, {"particle_radius", 0.01},
                           {"domain", {{"min", {-1.0, -1.0}}, {"max", {2.0, 2.0}}}}};
    scene["fluid"]["blocks"] = Json::array({{{"min", {0.3, 0.0}}, {"max", {0.7, 0.4}}}});
    scene["effects"] = Json::object();
    Json b = box("pusher", "dynamic", 0.15, 0.2, 0.1, 0.1);
    b["density"] = 1000;
    b["velocity"] = {1.0, 0.0};
    scene["rigid_bodies"] = Json::array({b});
    BuiltScene s = test::buildFromJson(scene);
    Simulation& sim = *s.simulation;
    auto total = [&] {
        return Vec3d(sim.diagnostics().linearMomentum + s.rigid->states()[0].mass * s.rigid->states()[0].linearVelocity);
    };
    const Vec3d p0 = total();
    double bodyChange = 0;
    while (sim.time() < 0.3) sim.step(0.3);
    bodyChange = std::abs(s.rigid->states()[0].linearVelocity.x() - 1.0);
    EXPECT_GT(bodyChange, 0.05);  // the fluid really slowed the body down
    std::printf("measured: momentum drift %.3g of %.3g kg m/s, body slowed by %.3f m/s\n", (total() - p0).norm(), p0.norm(), bodyChange);
    EXPECT_LT((total() - p0).norm(), 1e-3 * p0.norm()) << (total() - p0).transpose();
}

// A motor-driven paddle turns at its target speed against the water, which brakes it: the fluid torque
// opposes the rotation and the motor supplies the opposite.
TEST(RigidCoupling, MotorPaddleTurnsAtTargetSpeedAgainstFluidTorque2d) {
    Json scene = tank2d(1.0, 1.0, 0.8, 1.0);
    Json p = box("paddle", "motor", 0.5, 0.4, 0.3, 0.05);
    p["density"] = 1000;
    p["motor"] = {{"rpm", 60.0}, {"max_torque", 1000.0}};
    scene["rigid_bodies"] = Json::array({p});
    BuiltScene s = test::buildFromJson(scene);
    const Averages a = settle(s, 0, 0.5, 1.0);
    const BodyState& st = s.rigid->states()[0];
    std::printf("measured: paddle %.3f rad/s (target %.3f), fluid torque %.3f N m/m, motor %.3f N m/m\n",
                st.angularVelocity.z(), 2 * M_PI, st.meanFluidTorque.z(), st.meanMotorTorque);
    EXPECT_NEAR(st.angularVelocity.z(), 2 * M_PI, 0.05 * 2 * M_PI);
    EXPECT_NEAR((st.centreOfMass - Vec3d(0.5, 0.4, 0)).norm(), 0, 1e-3);  // the hinge holds it
    EXPECT_LT(st.meanFluidTorque.z(), 0);
    EXPECT_GT(st.meanMotorTorque, 0);
    (void)a;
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

// 3D: a box held under water feels ρ g V upwards. Measured at r = 0.02 m: +0.1 % for this box (10 r
// tall); a box only 6 r tall gets −12 % (−3.4 % at r = 0.01 m): when the inset sample layers of opposite
// faces are closer than the kernel support, they share ψ and push less. Bodies should be ≳ 8 r thick.
TEST(RigidCoupling, SubmergedFixedBoxFeelsArchimedesForce3d) {
    Json scene = tank3d(0.6, 0.4, 0.02);
    scene["rigid_bodies"] = Json::array({{{"name", "block"}, {"shape", "box"}, {"position", {0.3, 0.2, 0.3}},
                                          {"size", {0.24, 0.2, 0.24}}}});
    BuiltScene s = test::buildFromJson(scene);
    const Averages a = settle(s, 0, 1.0, 1.5);
    const double expected = rho0 * g * 0.24 * 0.2 * 0.24;
    std::printf("measured: 3D vertical force %.2f N, rho g V = %.2f N\n", a.force.y(), expected);
    EXPECT_NEAR(a.force.y() / expected, 1.0, 0.05);
}

// 3D, through assimp: a sphere of half the water's density, loaded from an OBJ file, floats with its
// centre on the water line (by symmetry the submerged half displaces half its volume).
TEST(RigidCoupling, HalfDensitySphereMeshFloatsHalfSubmerged3d) {
    const std::string path = test::scratchPath("float_sphere.obj").string();
    writeObj(makeSphereMesh(0.1, 3), path);
    const double W = 0.6, r = 0.02;
    Json scene = tank3d(W, 0.3, r);
    scene["rigid_bodies"] = Json::array({{{"name", "ball"}, {"shape", "mesh"}, {"mesh", path}, {"type", "dynamic"},
                                          {"density", 500.0}, {"position", {0.3, 0.35, 0.3}}}});
    BuiltScene s = test::buildFromJson(scene);
    std::remove(path.c_str());
    const Averages a = settle(s, 0, 2.0, 3.0);
    const double V = s.rigid->states()[0].volume;
    // Water level: fluid volume plus the displaced half sphere, over the tank's floor area.
    const double level = (s.simulation->fluid().size() * double(s.simulation->particleVolume()) + 0.5 * V) / (W * W);
    std::printf("measured: sphere centre %.4f m, water level %.4f m (R = 0.1 m)\n", a.position.y(), level);
    EXPECT_NEAR(a.position.y(), level, 0.1 * 0.2);  // within 10 % of the height (diameter)
    EXPECT_NEAR(a.force.y(), 500 * V * g, 0.05 * 500 * V * g);
}

// A 3-blade propeller (our generated mesh, through assimp) on a motor at 150 RPM about +y in a tank:
// the water brakes it (fluid torque against the rotation, the motor supplies it) and, by its pitch, it
// screws towards +y (thrust +y) while pushing the water down. Regression values at r = 0.015 m, from
// t = 0.5 s to 1 s: see the printed line; the tolerance is the sign plus ±30 % on magnitudes, because the
// settled values still change with resolution and the flow is unsteady.
constexpr double kSettledTorque = 6.89;  // N m, measured 2026-12-13
constexpr double kSettledThrust = 25.9;  // N, measured 2026-12-13 (motor velocity-driven in the solve)
TEST(RigidCoupling, PropellerAt150RpmBrakesAndThrustsAlongItsPitch3d) {
    const std::string path = test::scratchPath("test_propeller.obj").string();
    PropellerSettings ps;
    ps.diameter = 0.3, ps.pitch = 0.25, ps.chord = 0.08, ps.thickness = 0.03, ps.hubRadius = 0.04;
    writeObj(makePropellerMesh(ps), path);
    const double r = 0.015;
    Json scene = tank3d(0.8, 0.5, r);
    scene["rigid_bodies"] = Json::array({{{"name", "propeller"}, {"shape", "mesh"}, {"mesh", path}, {"type", "motor"},
                                          {"density", 1000.0}, {"position", {0.4, 0.25, 0.4}},
                                          {"surface_offset", 0.0},
                                          {"motor", {{"axis", {0, 1, 0}}, {"rpm", 150.0}, {"max_torque", 50.0}}}}});
    BuiltScene s = test::buildFromJson(scene);
    std::remove(path.c_str());
    const Averages a = settle(s, 0, 0.5, 1.0);
    const BodyState& st = s.rigid->states()[0];
    const double thrust = a.force.y() - rho0 * g * st.volume;  // the fluid force less the buoyancy
    std::printf("measured: propeller %.2f rad/s (target %.2f), fluid torque %.4f N m, motor %.4f N m, thrust %.4f N\n",
                st.angularVelocity.y(), 150 * 2 * M_PI / 60, st.meanFluidTorque.y(), st.meanMotorTorque, thrust);
    EXPECT_NEAR(st.angularVelocity.y(), 150 * 2 * M_PI / 60, 0.05 * 150 * 2 * M_PI / 60);
    EXPECT_LT(st.meanFluidTorque.y(), 0);
    EXPECT_GT(thrust, 0);
    EXPECT_NEAR(-st.meanFluidTorque.y(), kSettledTorque, 0.3 * kSettledTorque);
    EXPECT_NEAR(thrust, kSettledThrust, 0.3 * kSettledThrust);
    EXPECT_EQ(s.simulation->diagnostics().nonFinite, 0u);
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
    while (sim.time() < 0.2 - 1e-9) sim.step(0.2);
    EXPECT_NEAR(s.rigid->states()[0].centreOfMass.x(), 0.4, 1e-6);
    EXPECT_NEAR(s.rigid->states()[0].linearVelocity.x(), 1.0, 1e-6);
    EXPECT_LT(s.rigid->states()[0].meanFluidForce.x(), 0.0);
    while (sim.time() < 0.6 - 1e-9) sim.step(0.6);
    EXPECT_NEAR(s.rigid->states()[0].centreOfMass.x(), 0.6, 1e-6);
    EXPECT_NEAR(s.rigid->states()[0].linearVelocity.norm(), 0.0, 1e-9);
    // The samples sit where the body is.
    const auto& xb = sim.boundary().get<Vec3>("x");
    double meanX = 0;
    for (std::size_t k = sim.movingBoundaryBegin(); k < xb.size(); ++k) meanX += xb[k].x();
    meanX /= double(xb.size() - sim.movingBoundaryBegin());
    EXPECT_NEAR(meanX, 0.6, 1e-4);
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
    std::printf("measured: shelf force %.2f N/m, water weight %.2f N/m\n", a.force.y(), weight);
    EXPECT_NEAR(-a.force.y() / weight, 1.0, 0.05);  // pushed down
    EXPECT_EQ(s.simulation->diagnostics().outsideDomain, 0u);
}
