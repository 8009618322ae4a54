// The micropolar spin exchange with rigid bodies (fluid/effects/micropolar_body_spin.h): the ω smoothing at a
// moving body's samples, solved implicitly with the body, which receives the opposite torque.
//
// The scenes are 2D, in zero gravity and without walls, so that nothing but the fluid and the body acts: a
// 0.1 m square box (1000 kg/m³: m = 10 kg/m, I = m (a² + b²)/12 = 1/60 kg m²/m about its centre) in a
// 0.4 m block of 1 cm particles (m = 0.4 kg/m, spin inertia Θ m = 0.8 kg m²/m each: the ring of fluid
// around the box has about two thousand times the box's I). The micropolar transfer is off (ν_t = 0):
// its non-central pair forces and its −2ω relaxation do not conserve angular momentum by themselves
// (Micropolar.AngularMomentumDriftIsSmall), which would hide an error of the exchange.
#include "test_util.h"

#include "coupling/rigid_coupling.h"
#include "fluid/effects/micropolar.h"

#include <gtest/gtest.h>

using namespace swirl;

namespace {

constexpr double kBoxMass = 10.0;                                 // kg/m
constexpr double kBoxInertia = kBoxMass * (0.01 + 0.01) / 12.0;  // kg m²/m about the centre
constexpr double kTheta = 2.0;                                    // m²

Micropolar& micropolarOf(Simulation& sim) {
    if (Micropolar* m = sim.findEffect<Micropolar>()) return *m;
    throw std::logic_error("no micropolar effect");
}

// The box (dynamic unless `type` says otherwise) at the centre of the block, spinning at `spin` rad/s.
BuiltScene boxInBlob(double spin, const Json& micropolar, const std::string& type = "dynamic") {
    Json scene;
    scene["name"] = "body_spin";
    scene["simulation"] = {{"dimension", 2}, {"particle_radius", 0.01}, {"domain", {{"min", {-1.0, -1.0}}, {"max", {2.0, 2.0}}}}};
    scene["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {0.4, 0.4}}}});
    Json mp = micropolar;
    if (!mp.contains("body_spin")) mp["body_spin"] = true;
    mp["transfer"] = 0.0;
    mp["inertia"] = kTheta;
    scene["effects"]["micropolar"] = mp;
    Json b = {{"name", "box"}, {"shape", "box"}, {"type", type}, {"position", {0.2, 0.2}}, {"size", {0.1, 0.1}}, {"density", 1000}};
    if (type == "motor")
        b["motor"] = {{"rpm", spin * 60 / (2 * M_PI)}, {"max_torque", 1000}};
    else
        b["angular_velocity"] = {0.0, 0.0, spin};
    scene["rigid_bodies"] = Json::array({b});
    return test::buildFromJson(scene);
}

// z-components of the fluid's orbital (Σ m x × v) and spin (Θ Σ m ω) angular momentum, kg m²/s per metre.
struct FluidAngularMomentum {
    double orbital = 0, spin = 0;
};
FluidAngularMomentum fluidAngularMomentum(Simulation& sim) {
    const auto& x = sim.fluid().get<Vec3>("x");
    const auto& v = sim.fluid().get<Vec3>("v");
    const auto& w = sim.fluid().get<Vec3>("micropolar.omega");
    const double m = sim.particleMass();
    FluidAngularMomentum L;
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
        L.orbital += m * x[i].cast<double>().cross(v[i].cast<double>()).z();
        L.spin += m * kTheta * double(w[i].z());
    }
    return L;
}

double bodyAngularMomentum(const BodyState& st) {
    return kBoxMass * st.centreOfMass.cross(st.linearVelocity).z() + kBoxInertia * st.angularVelocity.z();
}

}  // namespace

// A box spinning at 10 rad/s in fluid at rest: the fluid's spin brakes it, and the spin it loses is the
// fluid's gain. Pressure is a central pair force and the exchange a couple computed from the fluid's own
// change, so the total Σ m x × v + Θ Σ m ω + (m c × V + I Ω) of fluid and box stays what it was to round-off:
// the fluid's ω and v are single precision (ulp 6e-8 of each term), Bullet's body velocity too, over 40 steps
// (measured: 2.4e-7 of the box's initial L; bound 1e-6). An exchange that lost or made spin, or a torque that
// did not reach the body, drifts by the box's whole change (more than half of its L, checked).
TEST(MicropolarBodySpin, FluidSpinAndBodyAngularMomentumIsConservedInZeroGravity2d) {
    BuiltScene s = boxInBlob(10.0, Json::object());
    Simulation& sim = *s.simulation;
    const BodyState& st = s.rigid->states()[0];
    ASSERT_NEAR(st.mass, kBoxMass, 1e-9);
    auto total = [&] {
        const FluidAngularMomentum f = fluidAngularMomentum(sim);
        return f.orbital + f.spin + bodyAngularMomentum(st);
    };
    const double body0 = bodyAngularMomentum(st), total0 = total();
    double worst = 0;
    for (int k = 0; k < 40; ++k) {
        sim.step();
        worst = std::max(worst, std::abs(total() - total0));
    }
    const FluidAngularMomentum f = fluidAngularMomentum(sim);
    std::printf("measured: body L %.5f -> %.5f kg m^2/s, fluid spin %.5f, orbital %.3e; max |L - L0| %.3e = %.3e of L_body(0)\n",
                body0, bodyAngularMomentum(st), f.spin, f.orbital, worst, worst / body0);
    EXPECT_LT(bodyAngularMomentum(st), 0.5 * body0) << "the fluid's spin must have braked the box";
    EXPECT_GT(f.spin, 0.25 * body0) << "the box's spin went into the fluid's ω";
    EXPECT_LT(worst, 1e-6 * body0);
}

// A free box at rest in fluid whose ω is a uniform 5 rad/s: the box picks the spin up and turns the way the
// fluid spins, towards its ω and not past it (an implicit relaxation does not overshoot). The fluid's spin loss
// is the exchange's impulse Σ τ Δt, to round-off: ω is single precision, and at 5 rad/s (ulp 4.8e-7) the
// smoothing's increments below half an ulp are lost, up to 5.8e-3 N m s over 1,500 particles and 20 steps if
// all went one way; measured 3.9e-4 of the impulse (3.5e-5 N m s), bound 1e-3 of it. The box's I Ω is that impulse
// plus the pressure's, which a turning square meets (the fluid torque the coupling reports, round-off 1e-6:
// Bullet's single precision; measured 2e-8). With `body_spin` off the box stays at rest but for the settling
// block's pressure (measured 6e-8 rad/s; bound 1e-5).
TEST(MicropolarBodySpin, FreeBoxPicksUpTheSpinOfTheFluidAroundIt2d) {
    struct Run {
        double omega = 0, fluidLoss = 0, exchangeImpulse = 0, fluidTorqueImpulse = 0;
    };
    auto run = [](bool exchange) {
        BuiltScene s = boxInBlob(0.0, {{"body_spin", exchange}});
        Simulation& sim = *s.simulation;
        auto& w = sim.fluid().get<Vec3>("micropolar.omega");
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) w[i] = Vec3(0, 0, 5);
        const double spin0 = fluidAngularMomentum(sim).spin;
        Run r;
        for (int k = 0; k < 20; ++k) {
            sim.step();
            if (exchange) r.exchangeImpulse += micropolarOf(sim).lastBodySpinTorques().at(0).z() * sim.dt();
            r.fluidTorqueImpulse += s.rigid->states()[0].fluidTorque.z() * sim.dt();
        }
        r.fluidLoss = spin0 - fluidAngularMomentum(sim).spin;
        r.omega = s.rigid->states()[0].angularVelocity.z();
        return r;
    };
    const Run on = run(true), off = run(false);
    std::printf("measured: box Omega %.5f rad/s, I Omega %.6e, fluid torque impulse %.6e, exchange impulse %.6e, fluid spin loss "
                "%.6e; without the exchange Omega %.3e\n",
                on.omega, kBoxInertia * on.omega, on.fluidTorqueImpulse, on.exchangeImpulse, on.fluidLoss, off.omega);
    EXPECT_GT(on.omega, 0.5) << "rad/s: the box turns with the fluid's spin";
    EXPECT_LT(on.omega, 5.0) << "rad/s: not past the fluid's ω";
    EXPECT_NEAR(on.fluidLoss, on.exchangeImpulse, 1e-3 * on.exchangeImpulse);
    EXPECT_NEAR(kBoxInertia * on.omega, on.fluidTorqueImpulse, 1e-6 * on.exchangeImpulse);
    EXPECT_LT(std::abs(off.omega), 1e-5);
}

// A motor holds its box at 10 rad/s: the fluid cannot slow it, the motor supplies the spin the fluid takes. The
// exchange's torque reaches the body, so the motor's torque balances it (with the pressure torque, which
// a square turning in fluid at rest also has): the fluid torque the coupling reports includes the exchange's.
TEST(MicropolarBodySpin, MotorSuppliesTheSpinTheFluidTakes2d) {
    BuiltScene s = boxInBlob(10.0, Json::object(), "motor");
    Simulation& sim = *s.simulation;
    Micropolar& mp = micropolarOf(sim);
    double spinTorque = 0, fluidTorque = 0, gained = 0;
    const double spin0 = fluidAngularMomentum(sim).spin;
    for (int k = 0; k < 20; ++k) {
        sim.step();
        spinTorque += mp.lastBodySpinTorques().at(0).z() * sim.dt();
        fluidTorque += s.rigid->states()[0].fluidTorque.z() * sim.dt();
    }
    gained = fluidAngularMomentum(sim).spin - spin0;
    std::printf("measured: exchange impulse %.5e, fluid torque impulse %.5e, fluid spin gained %.5e N m s; Omega %.4f\n", spinTorque,
                fluidTorque, gained, s.rigid->states()[0].angularVelocity.z());
    EXPECT_LT(spinTorque, 0.0) << "the fluid's spin brakes the box";
    EXPECT_NEAR(-spinTorque, gained, 1e-5 * gained) << "what the fluid gains the box gives";
    EXPECT_LT(fluidTorque, spinTorque * 0.999) << "the reported fluid torque includes the exchange's";
}
