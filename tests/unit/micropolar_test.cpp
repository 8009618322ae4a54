// The micropolar model (fluid/effects/micropolar.h) and its comparators, checked on properties of the
// continuous model: momentum exchange, the curl of a rigid rotation, energy, and the VC sign.
#include "test_util.h"
#include "fluid/checksum.h"

#include "fluid/sph_operators.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

using namespace swirl;

namespace {

// A free cube of fluid (no walls, no gravity) at r = 1 cm, 14³ particles.
Json freeBlob(const Json& effects, int dim = 3) {
    Json lo = dim == 3 ? Json::array({0, 0, 0}) : Json::array({0, 0});
    Json hi = dim == 3 ? Json::array({0.28, 0.28, 0.28}) : Json::array({0.6, 0.6});
    return {{"simulation", {{"dimension", dim}, {"particle_radius", 0.01}, {"sort_every", 0}}},
            {"fluid", {{"blocks", Json::array({{{"min", lo}, {"max", hi}}})}}},
            {"effects", effects}};
}

void randomise(Simulation& sim, double vScale, double wScale, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> n(0.f, 1.f);
    auto& v = sim.fluid().get<Vec3>("v");
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) v[i] = Real(vScale) * Vec3(n(rng), n(rng), n(rng));
    if (sim.fluid().has("micropolar.omega")) {
        auto& w = sim.fluid().get<Vec3>("micropolar.omega");
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) w[i] = Real(wScale) * Vec3(n(rng), n(rng), n(rng));
    }
}

Effect& effectNamed(Simulation& sim, const std::string& name) {
    for (auto& e : sim.effects())
        if (e->name() == name) return *e;
    throw std::logic_error("no effect " + name);
}

std::uint64_t hashState(const Simulation& sim) { return stateChecksum(sim); }

struct Energies {
    double kinetic = 0, rotational = 0;
    double total() const { return kinetic + rotational; }
};
Energies energies(const Simulation& sim, double theta) {
    Energies e;
    const auto& v = sim.fluid().get<Vec3>("v");
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) e.kinetic += 0.5 * sim.particleMass() * v[i].squaredNorm();
    if (sim.fluid().has("micropolar.omega")) {
        const auto& w = sim.fluid().get<Vec3>("micropolar.omega");
        for (std::size_t i = 0; i < sim.fluid().size(); ++i)
            e.rotational += 0.5 * sim.particleMass() * theta * w[i].squaredNorm();
    }
    return e;
}

// Everything the model adds before the step size is known: its pair pass (which runs as the DFSPH factors' stage)
// and the accelerations stage.
void addMicropolarAccelerations(Effect& micropolar, Simulation& sim) {
    micropolar.computeFactors(sim);
    micropolar.addAccelerations(sim);
}

}  // namespace

TEST(Micropolar, LinearMomentumExchangeIsPairwiseAntisymmetric) {
    BuiltScene s = test::buildFromJson(freeBlob({{"micropolar", {{"transfer", 0.3}, {"mode", "paper"}}}}));
    Simulation& sim = *s.simulation;
    randomise(sim, 0.5, 20.0, 1);
    sim.updateNeighborhoods();
    sim.computeDensities();
    addMicropolarAccelerations(effectNamed(sim, "micropolar"), sim);
    const auto& a = sim.fluid().get<Vec3>("a");
    Vec3d total = Vec3d::Zero();
    double scale = 0;
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
        total += sim.particleMass() * a[i].cast<double>();
        scale += sim.particleMass() * a[i].cast<double>().norm();
    }
    ASSERT_GT(scale, 0);
    // Float round-off of ~40 terms per particle: 1e-6 of the summed magnitudes.
    EXPECT_LT(total.norm(), 1e-6 * scale) << "Σ m a = " << total.transpose() << ", Σ m |a| = " << scale;
}

TEST(Micropolar, CurlOfRigidRotationIsTwiceTheAngularVelocity) {
    // v = Ω × x: ∇×v = 2Ω. With ω = 0, eq. (9) gives Θ Dω/Dt = ν_t ∇×v, so α Θ/ν_t is the model's curl.
    const double nu_t = 0.2, theta = 2.0;
    BuiltScene s = test::buildFromJson(freeBlob({{"micropolar", {{"transfer", nu_t}, {"inertia", theta}, {"mode", "paper"}}}}));
    Simulation& sim = *s.simulation;
    const Vec3 omega(0.3f, -0.5f, 0.8f);
    auto& v = sim.fluid().get<Vec3>("v");
    const auto& x = sim.fluid().get<Vec3>("x");
    const Vec3 centre = Vec3::Constant(0.14f);
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) v[i] = omega.cross(x[i] - centre);
    sim.updateNeighborhoods();
    sim.computeDensities();
    addMicropolarAccelerations(effectNamed(sim, "micropolar"), sim);
    const auto& alpha = sim.fluid().get<Vec3>("micropolar.alpha");
    const OperatorContext ops{sim.fluidNeighbors(), sim.boundaryNeighbors(), x.data(),
                              sim.fluid().get<Real>("density").data(), sim.particleMass(), nullptr, nullptr,
                              sim.restDensity(), sim.kernel().supportRadius() * sim.kernel().supportRadius()};
    double worstModel = 0, worstDifference = 0;
    int interior = 0;
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
        if ((x[i] - centre).cwiseAbs().maxCoeff() > 0.14f - 0.045f) continue;  // a full support inside
        ++interior;
        const Vec3 model = alpha[i] * Real(theta / nu_t);
        worstModel = std::max(worstModel, double((model - 2 * omega).norm() / (2 * omega.norm())));
        const Vec3 diff = differenceCurl(ops, i, v.data(), nullptr);
        worstDifference = std::max(worstDifference, double((diff - 2 * omega).norm() / (2 * omega.norm())));
    }
    ASSERT_GT(interior, 100);
    // The lattice gradient normalisation of the cubic spline at h = 2Δx is 1.020 (3D): 2 % plus float.
    EXPECT_LT(worstModel, 0.03);
    EXPECT_LT(worstDifference, 0.03);
    std::printf("  interior curl error: micropolar %.2f %%, difference curl %.2f %%\n", 100 * worstModel,
                100 * worstDifference);
}

TEST(Micropolar, ZeroTransferIsBitIdenticalToNoEffect) {
    const std::vector<std::string> coarse = {"simulation.particle_radius=0.004"};
    BuiltScene plain = test::buildShipped("assets/scenes/dam_break_2d.json", coarse);
    auto withZero = coarse;
    withZero.push_back("effects.micropolar={\"transfer\":0}");
    BuiltScene zero = test::buildShipped("assets/scenes/dam_break_2d.json", withZero);
    for (int i = 0; i < 80; ++i) {
        plain.simulation->step();
        zero.simulation->step();
    }
    EXPECT_EQ(hashState(*plain.simulation), hashState(*zero.simulation));
}

// The model's one pass computes the DFSPH factors too (StageHook::Factors): they must be the solver's own, to
// float rounding (~30 terms of a few ulps each in another order), at walls as inside, in 2D and in 3D.
TEST(Micropolar, OnePassFactorsAreTheSolversFactors) {
    for (const char* scene : {"assets/scenes/dam_break_2d.json", "assets/scenes/bench/dam_break_118k.json"}) {
        BuiltScene s = test::buildShipped(scene, {"simulation.particle_radius=" + std::string(std::strstr(scene, "2d") ? "0.004" : "0.04"),
                                                  "effects.micropolar={\"transfer\":0.1}"});
        Simulation& sim = *s.simulation;
        for (int i = 0; i < 20; ++i) sim.step();  // moving, against the walls
        sim.updateNeighborhoods();
        sim.computeDensities();
        effectNamed(sim, "micropolar").computeFactors(sim);
        const auto& alpha = sim.pressureSolver().factor();
        const std::vector<Real> onePass(alpha.data(), alpha.data() + sim.ownedCount());
        sim.pressureSolver().computeFactors(sim);
        double worst = 0;
        int atWalls = 0;
        for (std::size_t i = 0; i < sim.ownedCount(); ++i) {
            if (alpha[i] == Real(0)) {  // isolated: no pressure, in both
                EXPECT_EQ(onePass[i], Real(0)) << scene << ": particle " << i;
                continue;
            }
            worst = std::max(worst, std::abs(double(onePass[i]) / double(alpha[i]) - 1));
            atWalls += sim.boundaryNeighbors().count(i) > 0;
        }
        EXPECT_GT(atWalls, 30) << scene;
        EXPECT_LT(worst, 1e-5) << scene;
    }
}

// Closed box, no gravity, the paper's Fig. 4 comparison: MPSPH at ν_t = 0.05 (with η = 0.125) does not
// create kinetic + rotational energy, vorticity confinement with a large ε does. (At ν_t = 0.3 in this
// 5 mm-particle box the micropolar run gains energy: see the stability note in micropolar.h.)
TEST(Micropolar, TransferAtPaperParametersCreatesNoEnergyWhileVorticityConfinementDoes) {
    auto box = [](const Json& effects) {
        return Json{{"simulation", {{"dimension", 2}, {"particle_radius", 0.005}}},
                    {"fluid", {{"blocks", Json::array({{{"min", {0, 0}}, {"max", {0.3, 0.3}}}})}}},
                    {"boundaries", Json::array({{{"min", {0, 0}}, {"max", {0.3, 0.3}}}})},
                    {"effects", effects}};
    };
    auto swirlFlow = [](Simulation& sim) {
        // One vortex filling the box.
        auto& v = sim.fluid().get<Vec3>("v");
        const auto& x = sim.fluid().get<Vec3>("x");
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
            const double px = x[i][0] / 0.3, py = x[i][1] / 0.3, pi = 3.14159265358979;
            v[i] = Vec3(Real(-std::sin(pi * px) * std::cos(pi * py)), Real(std::cos(pi * px) * std::sin(pi * py)), 0);
        }
    };
    // Max over 150 steps of E(t)/E(0) − 1 for a set of effects.
    auto growth = [&](const Json& effects) {
        BuiltScene s = test::buildFromJson(box(effects));
        swirlFlow(*s.simulation);
        const double e0 = energies(*s.simulation, 2.0).total();
        double emax = e0;
        for (int i = 0; i < 150; ++i) {
            s.simulation->step();
            emax = std::max(emax, energies(*s.simulation, 2.0).total());
        }
        return emax / e0 - 1;
    };
    const double baseGrowth = growth(Json::object());
    const double mpGrowth = growth({{"micropolar", {{"transfer", 0.05}, {"mode", "paper"}}}});
    const double vcGrowth = growth({{"vorticity_confinement", {{"epsilon", 2.0}}}});
    std::printf("  max energy growth: classical %+.3f %%, micropolar %+.3f %%, vorticity confinement %+.3f %%\n",
                100 * baseGrowth, 100 * mpGrowth, 100 * vcGrowth);
    // The first steps' projection of the sampled field moves energy too (the classical run shows how much);
    // the transfer may add no more than 0.5 % of E(0) on top of that.
    EXPECT_LT(mpGrowth, baseGrowth + 0.005);
    EXPECT_GT(vcGrowth, baseGrowth + 0.5);
}

// Why a closed box spins up (micropolar.h, docs/cavity.md): the transfer's power is
// P = Σ m v·a + Σ m Θ ω·α = 2 ν_t Σ m (ω·c − |ω|²) with c ≈ ∇×v, exactly, because the two discrete curls
// are adjoint. At eq. (9)'s fixed point ω = ½ c, P = (ν_t/2) Σ m |c|² > 0: the inviscid model (8)–(9) then
// acts as a viscosity of −ν_t/2 on v (the classical micropolar model keeps a (ν_t/2) Δv that cancels it).
// Free blob, no walls, η = 0.
TEST(Micropolar, TransferPowerIsANegativeViscosityOnceOmegaFollowsTheCurl) {
    const double nu_t = 0.1, theta = 2.0;
    BuiltScene s = test::buildFromJson(
        freeBlob({{"micropolar", {{"transfer", nu_t}, {"inertia", theta}, {"omega_xsph", 0.0}, {"mode", "paper"}}}}));
    Simulation& sim = *s.simulation;
    auto& v = sim.fluid().get<Vec3>("v");
    auto& a = sim.fluid().get<Vec3>("a");
    auto& w = sim.fluid().get<Vec3>("micropolar.omega");
    const auto& alpha = sim.fluid().get<Vec3>("micropolar.alpha");
    const auto& x = sim.fluid().get<Vec3>("x");
    const double k = 2 * 3.14159265358979 / 0.28;  // one wavelength across the blob
    for (std::size_t i = 0; i < sim.fluid().size(); ++i)
        v[i] = Real(0.1) * Vec3(Real(std::sin(k * x[i][1])), Real(std::sin(k * x[i][2])), Real(std::sin(k * x[i][0])));
    sim.updateNeighborhoods();
    sim.computeDensities();
    Effect& mp = effectNamed(sim, "micropolar");
    addMicropolarAccelerations(mp, sim);  // ω = 0: α = (ν_t/Θ) c
    const double m = sim.particleMass();
    double curlSquared = 0;
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
        const Vec3 c = alpha[i] * Real(theta / nu_t);
        w[i] = Real(0.5) * c;
        a[i].setZero();
        curlSquared += m * c.cast<double>().squaredNorm();
    }
    addMicropolarAccelerations(mp, sim);
    double power = 0;
    for (std::size_t i = 0; i < sim.fluid().size(); ++i)
        power += m * (v[i].cast<double>().dot(a[i].cast<double>()) + theta * w[i].cast<double>().dot(alpha[i].cast<double>()));
    const double expected = 0.5 * nu_t * curlSquared;
    ASSERT_GT(expected, 0);
    std::printf("  transfer power %.6e W, (nu_t/2) sum m |c|^2 = %.6e W\n", power, expected);
    // An identity of the discrete operators: float round-off only.
    EXPECT_NEAR(power / expected, 1.0, 1e-3);
}

TEST(VorticityConfinement, AddsKineticEnergyToASingleVortex) {
    BuiltScene s = test::buildFromJson(freeBlob({{"vorticity_confinement", {{"epsilon", 0.1}}}}, 2));
    Simulation& sim = *s.simulation;
    auto& v = sim.fluid().get<Vec3>("v");
    const auto& x = sim.fluid().get<Vec3>("x");
    // A Lamb–Oseen vortex (core radius 0.1 m) centred in the blob.
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
        const Vec3 d = x[i] - Vec3(0.3f, 0.3f, 0);
        const double r2 = d.squaredNorm() + 1e-12;
        const double vt = (1 - std::exp(-r2 / 0.01)) / std::sqrt(r2) * 0.1;
        v[i] = Real(vt) * Vec3(-d[1], d[0], 0) / Real(std::sqrt(r2));
    }
    sim.updateNeighborhoods();
    sim.computeDensities();
    effectNamed(sim, "vorticity_confinement").addAccelerations(sim);
    const auto& a = sim.fluid().get<Vec3>("a");
    double power = 0;
    for (std::size_t i = 0; i < sim.fluid().size(); ++i) power += sim.particleMass() * v[i].dot(a[i]);
    EXPECT_GT(power, 0) << "confinement must accelerate the vortex, not damp it";
}

// Fluid at rest under a lid moving at 1 m/s: the fluid has no vortex to confine. With the wall samples in
// ω = ∇×v (walls_in_curl) the first row's ω is the lid's shear sheet, N points at the lid, and ε (N × ω)
// pushes that row against the lid's motion (what turned the Re = 10000 cavity, docs/cavity.md); with the
// default fluid-only ω there is no force at all.
TEST(VorticityConfinement, DefaultDoesNotPushFluidAgainstAMovingLid) {
    auto topRowForce = [](bool wallsInCurl) {
        BuiltScene s = test::buildFromJson(
            {{"simulation", {{"dimension", 2}, {"particle_radius", 0.01}}},
             {"fluid", {{"blocks", Json::array({{{"min", {0, 0}}, {"max", {0.4, 0.4}}}})}}},
             {"boundaries", {{{"shape", "box"}, {"min", {0, 0}}, {"max", {0.4, 0.4}}, {"lid_velocity", {1.0, 0}}}}},
             {"effects", {{"vorticity_confinement", {{"epsilon", 0.1}, {"walls_in_curl", wallsInCurl}}}}}});
        Simulation& sim = *s.simulation;
        sim.updateNeighborhoods();
        sim.computeDensities();
        effectNamed(sim, "vorticity_confinement").addAccelerations(sim);
        const auto& a = sim.fluid().get<Vec3>("a");
        const auto& x = sim.fluid().get<Vec3>("x");
        double fx = 0, fmax = 0;
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
            fmax = std::max(fmax, double(a[i].norm()));
            if (x[i][1] > 0.38f && x[i][0] > 0.05f && x[i][0] < 0.35f) fx += a[i][0];  // top row, away from corners
        }
        return std::make_pair(fx, fmax);
    };
    const auto [withWallsFx, withWallsMax] = topRowForce(true);
    const auto [fluidOnlyFx, fluidOnlyMax] = topRowForce(false);
    EXPECT_LT(withWallsFx, 0) << "the lid's shear sheet, confined, opposes the lid";
    EXPECT_GT(withWallsMax, 1.0);  // ε |ω| with |ω| ~ U / r = 100 /s: of order 10 m/s²
    EXPECT_EQ(fluidOnlyMax, 0.0);
    EXPECT_EQ(fluidOnlyFx, 0.0);
}

// The continuous model conserves Σ m (x × v) + Σ m Θ ω. The discrete transfer exchanges linear momentum
// pairwise but its torque x_ij × f_ij is not exactly returned to the spins, so the total drifts; measured
// here on a free blob with random v and ω and bounded at a few times the measured value.
TEST(Micropolar, AngularMomentumDriftIsSmall) {
    const double theta = 2.0;
    BuiltScene s = test::buildFromJson(freeBlob({{"micropolar", {{"transfer", 0.1}, {"inertia", theta}, {"mode", "paper"}}}}));
    Simulation& sim = *s.simulation;
    randomise(sim, 0.05, 2.0, 3);
    auto angularMomentum = [&](double& scale) {
        const auto& x = sim.fluid().get<Vec3>("x");
        const auto& v = sim.fluid().get<Vec3>("v");
        const auto& w = sim.fluid().get<Vec3>("micropolar.omega");
        Vec3d L = Vec3d::Zero();
        scale = 0;
        const double m = sim.particleMass();
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) {
            const Vec3d orbital = m * x[i].cast<double>().cross(v[i].cast<double>());
            const Vec3d spin = m * theta * w[i].cast<double>();
            L += orbital + spin;
            scale += orbital.norm() + spin.norm();
        }
        return L;
    };
    double scale0 = 0, scale = 0;
    const Vec3d L0 = angularMomentum(scale0);
    double worst = 0;
    for (int i = 0; i < 40; ++i) {
        sim.step();
        worst = std::max(worst, (angularMomentum(scale) - L0).norm() / scale0);
    }
    std::printf("  max |L(t) - L(0)| / Σ|L_i| over 40 steps: %.3e\n", worst);
    EXPECT_LT(worst, 0.02);
}
