// Properties of single stages that the scene-level tests do not pin: the size of the viscous acceleration and
// what the pressure solves' warm start buys. Both were found unguarded by mutation testing (docs/testing.md,
// "Mutation testing"): ν Δv 5 % too strong and the warm start dropped passed every other test.
#include "test_util.h"

#include "coupling/rigid_coupling.h"
#include "fluid/sph_operators.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

using namespace swirl;

namespace {

// A free 2D block (no walls, no gravity) with the effects given, built and initialised; no divergence solve, and
// a density solve that may stop before its first iteration.
BuiltScene freeBlock(double r, double side, const Json& effects) {
    Json s;
    s["name"] = "solver_properties";
    s["simulation"] = {{"dimension", 2}, {"particle_radius", r}, {"domain", {{"min", {-1.0, -1.0}}, {"max", {2.0, 2.0}}}},
                       {"pressure", {{"divergence_solver", false}, {"min_iterations", 0}}}};
    s["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {side, side}}}});
    s["effects"] = effects;
    return test::buildFromJson(s);
}

// A 2D column at rest: 60 × 60 particles of r = 5 mm in a 0.3 m box, gravity, XSPH; `pressure` as given (CG
// unless it says otherwise).
BuiltScene restingColumn(const Json& pressure) {
    Json s;
    s["name"] = "solver_options";
    s["simulation"] = {{"dimension", 2}, {"particle_radius", 0.005}, {"time_step", {{"max", 0.002}}}, {"pressure", pressure}};
    s["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {0.3, 0.3}}}});
    s["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {0.3, 0.4}}}});
    s["effects"]["gravity"] = {{"g", {0.0, -9.81}}};
    s["effects"]["xsph"] = {{"epsilon", 0.1}};
    return test::buildFromJson(s);
}

// Density-solve iterations per step over steps 50–150 (after the start's transient) of a fresh run.
double meanDensityIterations(Simulation& sim) {
    long count = 0;
    for (int k = 0; k < 150; ++k) {
        sim.step();
        if (k >= 50) count += sim.lastStep().pressureIterations;
    }
    return count / 100.0;
}

}  // namespace

// u = c y² (v = 0) has ν Δu = 2 ν c: one step of the viscosity effect alone (the divergence solve off, the
// density solve allowed zero iterations, so no pressure acts) must change the interior's velocity by Δt · 2 ν c. The SPH Laplacian of a quadratic on the
// lattice is 2 % low (the 0.01 h² regulariser and the lattice sum; measured 0.9795 of 2 ν c); a regression
// pin at ±1 % of that: ν Δv 5 % too strong or too weak fails, and a change of the operator's discretisation has
// to update it deliberately.
TEST(Viscosity, AccelerationOfAQuadraticShearFlowIsNuTimesItsLaplacian) {
    const double r = 0.01, side = 0.4, nu = 0.01, c = 1.0;
    BuiltScene s = freeBlock(r, side, {{"viscosity", {{"nu", nu}}}});
    Simulation& sim = *s.simulation;
    auto& v = sim.fluid().get<Vec3>("v");
    const auto& x = sim.fluid().get<Vec3>("x");
    const std::size_t n = sim.fluid().size();
    std::vector<Vec3> x0(n), v0(n);
    for (std::size_t i = 0; i < n; ++i) {
        v[i] = Vec3(Real(c * x[i][1] * x[i][1]), 0, 0);
        x0[i] = x[i];
        v0[i] = v[i];
    }
    sim.step();
    // The store may have been re-sorted in the step: match particles by their start position (they moved by
    // at most |v| Δt < r).
    const double h = 4 * r;
    double ratio = 0, worstY = 0;
    int interior = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3 p = x[i] - Real(sim.dt()) * v[i];
        if (p[0] < h + r || p[0] > side - h - r || p[1] < h + r || p[1] > side - h - r) continue;
        std::size_t j = 0;
        double best = 1e9;
        for (std::size_t k = 0; k < n; ++k)
            if (double d = (x0[k] - p).squaredNorm(); d < best) best = d, j = k;
        ASSERT_LT(std::sqrt(best), 0.1 * r);
        const Vec3 a = (v[i] - v0[j]) / Real(sim.dt());
        ratio += a[0] / (2 * nu * c);
        worstY = std::max(worstY, std::abs(double(a[1])) / (2 * nu * c));
        ++interior;
    }
    ASSERT_GT(interior, 100);
    ASSERT_EQ(sim.lastStep().pressureIterations, 0) << "no pressure may act in this step";
    ratio /= interior;
    std::printf("measured: a_x / (2 nu c) = %.5f over %d interior particles, |a_y| up to %.2e of it; %d density iterations\n", ratio, interior,
                worstY, sim.lastStep().pressureIterations);
    EXPECT_NEAR(ratio, 0.9795, 0.01);
    EXPECT_LT(worstY, 1e-3);  // a shear along x drives nothing along y (measured: 0)
}

// The warm start (simulation.pressure.warm_start, a share of last step's pressure applied first) exists to save
// iterations: in a 2D column at rest (60 × 60 particles, CG, the default 0.01 % tolerance) the density solve
// after the start's transient needs fewer with it than from zero. Measured over steps 50–150, per step: 22.8
// from zero, 19.2 with the default 0.5, 12.3 with 1 (the divergence solve stays at its one minimum
// iteration). The test asks for at least 5 % fewer at 0.5 and 25 % fewer at 1: a warm start that is not
// applied gives the same count as none. The divergence solve's own share (divergence_warm_start) leaves the
// density solve's alone: with it at 0, 0.5 still gives 19.3.
TEST(DfsphWarmStart, CutsTheDensitySolveIterationsOfAColumnAtRest) {
    auto iterations = [](double warmStart, double divergenceWarmStart) {
        BuiltScene b = restingColumn({{"warm_start", warmStart}, {"divergence_warm_start", divergenceWarmStart}});
        return meanDensityIterations(*b.simulation);
    };
    const double none = iterations(0.0, 0.5), half = iterations(0.5, 0.5), full = iterations(1.0, 0.5);
    const double halfAlone = iterations(0.5, 0.0);
    std::printf("measured: density iterations per step: no warm start %.2f, 0.5: %.2f, 1: %.2f, 0.5 with the "
                "divergence solve from zero: %.2f\n", none, half, full, halfAlone);
    EXPECT_LT(half, 0.95 * none);
    EXPECT_LT(full, 0.75 * none);
    EXPECT_LT(halfAlone, 0.95 * none);
}

// The pressure solver's options, each by what it promises (docs/scene_format.md, simulation.pressure.*), on the
// 2D column at rest of restingColumn (CG unless said).

// Jacobi adds only non-negative pressure increments (max(0, compression) α/Δt², fluid/dfsph.cpp), and bounded_cg
// projects κ < 0 to 0 (fluid/dfsph_bounded_cg.cpp): with either, the stiffness κ of both solves never goes below
// zero, so a free surface is never pulled in. CG solves the linear system as it is and does produce negative κ at
// the surface of the same column (measured below), so the property is theirs, not the column's.
TEST(DfsphJacobi, PressureIsNeverNegativeWhereCgGoesBelowZero) {
    auto lowestKappa = [](const char* iteration) {
        BuiltScene b = restingColumn({{"iteration", iteration}});
        Simulation& sim = *b.simulation;
        double lowest = 0;
        for (int k = 0; k < 100; ++k) {
            sim.step();
            for (const char* field : {"dfsph.kappa", "dfsph.kappa_v"}) {
                const auto& kappa = sim.fluid().get<Real>(field);
                for (std::size_t i = 0; i < sim.fluid().size(); ++i) lowest = std::min(lowest, double(kappa[i]));
            }
        }
        return lowest;
    };
    const double jacobi = lowestKappa("jacobi"), bounded = lowestKappa("bounded_cg"), cg = lowestKappa("cg");
    std::printf("measured: lowest kappa over 100 steps: jacobi %.3e, bounded_cg %.3e, cg %.3e\n", jacobi, bounded, cg);
    EXPECT_GE(jacobi, 0.0);
    EXPECT_GE(bounded, 0.0);
    EXPECT_LT(cg, 0.0) << "CG is not clamped; if it stops going negative this test no longer tells them apart";
}

// bounded_cg is CG inside an active-set loop (fluid/dfsph_bounded_cg.cpp): in a 60-particle-deep column at rest it
// must keep CG's pace, not fall back to Jacobi's. Measured over steps 50–150, per step: CG 19.2, bounded_cg 16.6
// (with its larger warm start, bounded_warm_start 0.7), Jacobi 100 (its cap: it does not converge at Δt = 2 ms).
TEST(DfsphBoundedCg, KeepsCgsPaceInADeepColumn) {
    auto iterations = [](const char* iteration) {
        BuiltScene b = restingColumn({{"iteration", iteration}});
        return meanDensityIterations(*b.simulation);
    };
    const double cg = iterations("cg"), bounded = iterations("bounded_cg"), jacobi = iterations("jacobi");
    std::printf("measured: density iterations per step: cg %.2f, bounded_cg %.2f, jacobi %.2f\n", cg, bounded, jacobi);
    EXPECT_LE(bounded, 1.1 * cg);
    EXPECT_LT(bounded, 0.7 * jacobi);
}

// divergence_solver = false skips the divergence solve (Alg. 2): no divergence iteration runs, and the constant-
// density solve alone still holds the column: after 0.3 s its fastest particle moves no faster than twice the
// fastest with both solves (the lattice's start-up settling; measured 0.093 m/s without and 0.063 m/s with), far
// below the 0.44 m/s of a particle dropping one diameter.
TEST(DfsphOptions, WithoutTheDivergenceSolveNoneRunsAndTheDensitySolveHoldsTheColumn) {
    auto run = [](bool divergenceSolver, int& divergenceIterations) {
        BuiltScene b = restingColumn({{"divergence_solver", divergenceSolver}});
        Simulation& sim = *b.simulation;
        divergenceIterations = 0;
        while (sim.time() < 0.3 - 1e-9) {
            sim.step(0.3);
            divergenceIterations += sim.lastStep().divergenceIterations;
        }
        return sim.diagnostics().maxSpeed;
    };
    int without = 0, with = 0;
    const double speedWithout = run(false, without), speedWith = run(true, with);
    std::printf("measured: max speed %.4f m/s without the divergence solve (%d iterations), %.4f m/s with (%d)\n", speedWithout,
                without, speedWith, with);
    EXPECT_EQ(without, 0);
    EXPECT_GT(with, 0);
    EXPECT_LT(speedWithout, 2 * speedWith);
}

// cg_stop_on_compression stops the density solve once the mean compression (not the mean |error|) is within
// tolerance: fewer iterations for the same column (measured over steps 50–150: 19.2 per step against 13.9, 27 %
// fewer; the test asks for 5 %).
TEST(DfsphOptions, StopOnCompressionTakesFewerIterations) {
    auto iterations = [](bool stopOnCompression, double& error) {
        BuiltScene b = restingColumn({{"cg_stop_on_compression", stopOnCompression}});
        const double mean = meanDensityIterations(*b.simulation);
        error = b.simulation->lastStep().densityErrorPercent;
        return mean;
    };
    double errorOff = 0, errorOn = 0;
    const double off = iterations(false, errorOff), on = iterations(true, errorOn);
    std::printf("measured: density iterations per step %.2f (|error|) vs %.2f (compression only); errors %.4f / %.4f %%\n", off, on,
                errorOff, errorOn);
    EXPECT_LT(on, 0.95 * off);
}

// implicit_bodies = false (the pressure solve treats bodies explicitly) and rigid_substeps (Bullet steps per fluid
// step) change how a body is advanced, not where it floats: a half-density 0.1 m box in a 2D tank floats with
// its centre at the water level (Archimedes: draft h/2), the level from the particle count and the displaced
// area. Mean centre over [1.5, 2] s within 5 % of h of the level for each variant (the implicit single-step
// default included; measured −1.9 %, −1.2 %, −2.3 %), and the variants within 2 % of h of each other (measured 0.8 %).
TEST(RigidOptions, ExplicitCouplingAndSubstepsFloatAHalfDensityBoxAtTheLevel) {
    auto centreOverLevel = [](const Json& pressure, int substeps) {
        const double r = 0.01, W = 0.6, h = 0.1;
        Json s;
        s["name"] = "rigid_options";
        s["simulation"] = {{"dimension", 2}, {"particle_radius", r}, {"rigid_substeps", substeps}, {"pressure", pressure}};
        s["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {W, 0.3}}}});
        s["boundaries"] = Json::array({{{"shape", "box"}, {"min", {0.0, 0.0}}, {"max", {W, 0.6}}}});
        s["effects"]["gravity"] = {{"g", {0.0, -9.81}}};
        s["effects"]["xsph"] = {{"epsilon", 0.1}};
        s["rigid_bodies"] = Json::array({{{"name", "box"}, {"shape", "box"}, {"type", "dynamic"}, {"position", {0.3, 0.3}},
                                          {"size", {h, h}}, {"density", 500}}});
        BuiltScene b = test::buildFromJson(s);
        Simulation& sim = *b.simulation;
        double sum = 0;
        int samples = 0;
        while (sim.time() < 2.0 - 1e-9) {
            sim.step(2.0);
            if (sim.time() >= 1.5) sum += b.rigid->states()[0].centreOfMass.y(), ++samples;
        }
        const double fluidArea = double(sim.fluid().size()) * (2 * r) * (2 * r);
        const double level = (fluidArea + h * h / 2) / W;
        return (sum / samples - level) / h;
    };
    const double implicitOne = centreOverLevel(Json::object(), 1);
    const double explicitOne = centreOverLevel({{"implicit_bodies", false}}, 1);
    const double implicitFour = centreOverLevel(Json::object(), 4);
    std::printf("measured: (centre - level)/h: implicit %.4f, explicit %.4f, implicit with 4 substeps %.4f\n", implicitOne,
                explicitOne, implicitFour);
    for (double d : {implicitOne, explicitOne, implicitFour}) EXPECT_LT(std::abs(d), 0.05);
    EXPECT_NEAR(explicitOne, implicitOne, 0.02);
    EXPECT_NEAR(implicitFour, implicitOne, 0.02);
}

namespace {

// ν m Σ_i v_i · (Δv)_i over the fluid and its split (laplacianDissipation): a lid's power, moving bodies' work and
// the dissipation, for the state `sim` is in after a step, with every fluid velocity replaced by a random one.
struct ViscousPowerSplit {
    double total = 0, lid = 0, bodies = 0, dissipation = 0, magnitude = 0;  // magnitude: Σ_i of |each part|
};

ViscousPowerSplit splitViscousPower(Simulation& sim, double nu, unsigned seed) {
    std::srand(seed);
    auto& v = sim.fluid().get<Vec3>("v");
    for (std::size_t i = 0; i < v.size(); ++i)
        v[i] = Vec3(Real(std::rand() / double(RAND_MAX) - 0.5), Real(std::rand() / double(RAND_MAX) - 0.5),
                  sim.dimension() == 3 ? Real(std::rand() / double(RAND_MAX) - 0.5) : Real(0));
    const OperatorContext ops = sim.operators();
    const Vec3* vb = sim.boundary().get<Vec3>("v").data();
    const std::size_t staticEnd = std::min(sim.movingBoundaryBegin(), sim.boundary().size());
    const double mnu = double(sim.particleMass()) * nu;
    ViscousPowerSplit p;
    for (std::size_t i = 0; i < sim.ownedCount(); ++i) {
        const double total = mnu * double(laplacian(ops, i, v.data(), vb).dot(v[i]));
        const double lid = mnu * double(laplacianWallVelocityPart(ops, i, vb, staticEnd).dot(v[i]));
        double bodies = 0;  // the fluid's force from each moving sample (ν m term), at the sample's velocity
        forEachLaplacianBoundaryTerm(ops, i, v.data(), vb, [&](Index b, const Vec3& term) {
            if (std::size_t(b) >= staticEnd) bodies += mnu * double(term.dot(vb[b]));
        });
        const double dissipation = mnu * double(laplacianDissipation(ops, i, v.data(), vb, staticEnd));
        p.total += total, p.lid += lid, p.bodies += bodies, p.dissipation += dissipation;
        p.magnitude += std::abs(total) + std::abs(lid) + std::abs(bodies) + std::abs(dissipation);
    }
    return p;
}

}  // namespace

// The bounded micropolar mode gives back numerical dissipation only, so the viscous effects report ν Δv's
// dissipation apart from what walls and bodies put in (Simulation::addPhysicalPower). The split must be exact:
// lid power + bodies' work + dissipation = ν m Σ v_i · Δv_i, for the lid and ghost walls of the cavity and for a
// motor's moving samples in the propeller basin, with random velocities (float sums over a few thousand
// particles: 1e-5 of the parts' summed magnitudes is round-off, a missing term is of the order of the sums). The
// dissipation is negative: summed over the fluid it is −Σ_pairs w |v_i − v_j|²-like (not per particle).
TEST(Viscosity, PowerSplitsIntoWallPowerBodyWorkAndDissipation) {
    struct Case {
        const char* scene;
        std::vector<std::string> sets;
    };
    const Case cases[] = {
        {"assets/scenes/cavity_2d.json", {"simulation.particle_radius=0.01", "effects={\"viscosity\":{\"nu\":0.001},\"no_slip_walls\":{}}"}},
        {"assets/scenes/propeller.json", {"simulation.particle_radius=0.03", "effects.viscosity={\"nu\":0.001}"}},
    };
    for (const Case& c : cases) {
        BuiltScene s = test::buildShipped(c.scene, c.sets);
        Simulation& sim = *s.simulation;
        sim.step();
        const ViscousPowerSplit p = splitViscousPower(sim, 0.001, 7);
        std::printf("  %s: total %.5g W, lid %.5g, bodies %.5g, dissipation %.5g\n", c.scene, p.total, p.lid, p.bodies,
                    p.dissipation);
        EXPECT_NEAR(p.lid + p.bodies + p.dissipation, p.total, 1e-5 * p.magnitude) << c.scene;
        EXPECT_LT(p.dissipation, 0.0) << c.scene;
        if (std::string(c.scene).find("cavity") != std::string::npos) EXPECT_NE(p.lid, 0.0);
        else EXPECT_NE(p.bodies, 0.0);
    }
}

// simulation.pressure.correction_speed_share (PressureSolverSettings::compressionCorrectionSpeed U_c): the density
// solve removes a compression the particles already have no faster than moving them apart at U_c, and what it
// leaves is removed in the next steps. A free 2D block at rest (r = 5 mm, a fixed Δt, no gravity), one interior
// particle moved to 0.4 spacings from its neighbour (25 % compressed): without the limit one step pushes the
// pair apart at ~c 2r / Δt, so a shorter step pushes harder; that is the loop by which a particle squeezed under
// a landing body blew a film out (docs/status.md, "Known limits").
namespace {

struct SqueezedPair {
    double compression = 0;  // of the squeezed particle before the first step, ρ/ρ0 − 1
    double firstSpeed = 0;   // m/s, the fastest particle after the first step
    std::size_t limitedFirst = 0, limitedAfter = 0;  // StepReport::limitedCompressions in the first / last step
    double compressionAfter = 0;  // the largest ρ/ρ0 − 1 after `steps` steps
};

// U_c = share × 1 m/s (the speed scale of a scene at rest without gravity).
SqueezedPair squeezePair(double share, double dt, int steps) {
    const double r = 0.005, side = 0.2;
    Json s;
    s["name"] = "squeezed_pair";
    s["simulation"] = {{"dimension", 2}, {"particle_radius", r}, {"domain", {{"min", {-1.0, -1.0}}, {"max", {2.0, 2.0}}}},
                       {"time_step", {{"min", dt}, {"max", dt}}}, {"pressure", {{"correction_speed_share", share}}}};
    s["fluid"]["blocks"] = Json::array({{{"min", {0.0, 0.0}}, {"max", {side, side}}}});
    BuiltScene b = test::buildFromJson(s);
    Simulation& sim = *b.simulation;
    auto& x = sim.fluid().get<Vec3>("x");
    std::size_t centre = 0, right = 0;
    const Vec3 mid(Real(0.5 * side), Real(0.5 * side), 0);
    for (std::size_t i = 0; i < x.size(); ++i)
        if ((x[i] - mid).norm() < (x[centre] - mid).norm()) centre = i;
    const Vec3 next = x[centre] + Vec3(Real(2 * r), 0, 0);
    for (std::size_t i = 0; i < x.size(); ++i)
        if ((x[i] - next).norm() < (x[right] - next).norm()) right = i;
    x[centre] = x[right] - Vec3(Real(0.4 * 2 * r), 0, 0);
    SqueezedPair out;
    const auto maxCompression = [&] {
        const auto& rho = sim.fluid().get<Real>("density");
        double worst = 0;
        for (std::size_t i = 0; i < rho.size(); ++i) worst = std::max(worst, double(rho[i]) / sim.restDensity() - 1);
        return worst;
    };
    for (int k = 0; k < steps; ++k) {
        sim.step();
        const auto& v = sim.fluid().get<Vec3>("v");
        if (k == 0) {
            out.compression = maxCompression();  // the densities the first step's solve worked on
            for (std::size_t i = 0; i < v.size(); ++i) out.firstSpeed = std::max(out.firstSpeed, double(v[i].norm()));
            out.limitedFirst = sim.lastStep().limitedCompressions;
        }
        out.limitedAfter = sim.lastStep().limitedCompressions;
    }
    out.compressionAfter = maxCompression();
    return out;
}

}  // namespace

// Measured: 20.7 m/s after a step of 0.1 ms and 82.6 m/s after one of 25 µs without the limit (∝ 1/Δt); 2.6 and
// 2.2 m/s at U_c = 1 m/s. The squeezed pair parts at ~2–3 U_c, not U_c: d U_c Δt / 2r is the strain of
// neighbours all parting alike, and one pair at 0.4 spacings holds most of this compression. The test asks the
// unlimited push to grow at least 3× from the long step to the short one, the limited one by at most 20 %, and
// stay below 4 U_c.
TEST(DfsphCompressionLimit, AnExistingCompressionIsPushedApartAtASpeedThatDoesNotGrowAsTheStepShrinks) {
    const SqueezedPair freeLong = squeezePair(0.0, 1e-4, 1), freeShort = squeezePair(0.0, 2.5e-5, 1);
    const SqueezedPair limitedLong = squeezePair(1.0, 1e-4, 1), limitedShort = squeezePair(1.0, 2.5e-5, 1);
    std::printf("measured: compression %.1f %%; fastest particle after one step of 0.1 ms / 25 us: unlimited %.2f / %.2f m/s, "
                "U_c = 1 m/s %.2f / %.2f m/s (%zu / %zu particles limited)\n", 100 * freeLong.compression,
                freeLong.firstSpeed, freeShort.firstSpeed, limitedLong.firstSpeed, limitedShort.firstSpeed,
                limitedLong.limitedFirst, limitedShort.limitedFirst);
    EXPECT_GT(freeLong.compression, 0.2);
    EXPECT_EQ(freeLong.limitedFirst, 0u);
    EXPECT_GE(limitedLong.limitedFirst, 1u);
    EXPECT_GT(freeShort.firstSpeed, 3 * freeLong.firstSpeed);
    EXPECT_LT(limitedShort.firstSpeed, 1.2 * limitedLong.firstSpeed);
    EXPECT_LT(std::max(limitedLong.firstSpeed, limitedShort.firstSpeed), 4.0);
}

// Measured: 25.4 % before, 0.034 % after 60 steps of 0.1 ms at U_c = 1 m/s (the same block relaxes to its lattice's
// own residual), no particle limited in the last step.
TEST(DfsphCompressionLimit, WhatAStepLeavesIsRemovedInTheNextSteps) {
    const SqueezedPair p = squeezePair(1.0, 1e-4, 60);
    std::printf("measured: compression %.1f %% before, %.3f %% after 60 steps; %zu particles limited in the last\n",
                100 * p.compression, 100 * p.compressionAfter, p.limitedAfter);
    EXPECT_EQ(p.limitedAfter, 0u);
    EXPECT_LT(p.compressionAfter, 0.01);
}
