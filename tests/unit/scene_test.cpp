#include "test_util.h"

#include "app/run/run_limits.h"
#include "fluid/step_guard.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <cstring>
#include <cstdio>
#include <fstream>

using namespace swirl;

namespace {

Json minimalScene() {
    return Json::parse(R"({
      "simulation": { "dimension": 2, "particle_radius": 0.01 },
      "fluid": { "blocks": [ { "min": [0, 0], "max": [0.1, 0.1] } ] },
      "boundaries": [ { "min": [0, 0], "max": [0.2, 0.2] } ]
    })");
}

std::string errorOf(const Json& scene) {
    try {
        test::buildFromJson(scene);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(SceneErrors, UnknownKeyNamesPathAndSuggestsTheKnownKey) {
    Json s = minimalScene();
    s["simulation"]["particle_radus"] = 0.01;
    const std::string e = errorOf(s);
    EXPECT_NE(e.find("<test>: simulation.particle_radus: unknown key"), std::string::npos) << e;
    EXPECT_NE(e.find("did you mean 'particle_radius'"), std::string::npos) << e;
}

TEST(SceneErrors, WrongTypeNamesPathAndExpectedType) {
    Json s = minimalScene();
    s["simulation"]["end_time"] = "long";
    const std::string e = errorOf(s);
    EXPECT_NE(e.find("simulation.end_time: expected a number in [0, 1e+06] s, got the string \"long\""), std::string::npos) << e;
}

TEST(SceneErrors, OutOfRangeNamesPathAndRange) {
    Json s = minimalScene();
    s["simulation"]["particle_radius"] = -0.01;
    const std::string e = errorOf(s);
    EXPECT_NE(e.find("simulation.particle_radius: expected a number in (0, 10] m, got -0.01"), std::string::npos) << e;
}

TEST(SceneErrors, ArrayElementPathHasIndex) {
    Json s = minimalScene();
    s["fluid"]["blocks"][0]["velocity"] = Json::array({1, "x"});
    const std::string e = errorOf(s);
    EXPECT_NE(e.find("fluid.blocks[0].velocity: expected an array of 2 or 3 numbers m/s"), std::string::npos) << e;
}

TEST(SceneErrors, MissingRequiredKey) {
    Json s = minimalScene();
    s["fluid"]["blocks"][0].erase("max");
    const std::string e = errorOf(s);
    EXPECT_NE(e.find("fluid.blocks[0].max: missing"), std::string::npos) << e;
}

TEST(SceneErrors, UnknownEnumValueListsChoices) {
    Json s = minimalScene();
    s["boundaries"][0]["shape"] = "sphere";
    const std::string e = errorOf(s);
    EXPECT_NE(e.find("boundaries[0].shape: expected one of \"box\", got \"sphere\""), std::string::npos) << e;
}

TEST(SceneErrors, InconsistentValuesAreErrors) {
    Json s = minimalScene();
    s["simulation"]["time_step"] = {{"min", 0.01}, {"max", 0.001}};
    EXPECT_NE(errorOf(s).find("simulation.time_step: min"), std::string::npos);
    s = minimalScene();
    s["simulation"]["dimension"] = 3;
    EXPECT_NE(errorOf(s).find("].min: expected 3 numbers in a 3D scene, got 2"), std::string::npos);
    s = minimalScene();
    s["fluid"]["blocks"][0]["max"] = Json::array({-1, 0.1});
    EXPECT_NE(errorOf(s).find("fluid.blocks[0]: max must be greater than min"), std::string::npos);
}

TEST(SceneErrors, MalformedJsonNamesFileAndLine) {
    const test::ScratchDir work("scene_malformed");
    const std::string path = (work / "malformed.json").string();
    std::ofstream(path) << "{\n  \"simulation\": { \"dimension\": 2, }\n}\n";
    try {
        loadScene(path);
        FAIL() << "no error";
    } catch (const SceneError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find(path + ": malformed JSON"), std::string::npos) << m;
        EXPECT_NE(m.find("line 2"), std::string::npos) << m;
    }
}

TEST(SceneErrors, MissingFileIsAClearError) {
    EXPECT_THROW(loadScene("/nonexistent/scene.json"), SceneError);
}

TEST(SceneDefaults, EveryParameterIsFilledIn) {
    const Json r = resolveScene(minimalScene(), "<test>");
    EXPECT_EQ(r["simulation"]["pressure"]["max_density_error_percent"], 0.01);
    EXPECT_EQ(r["simulation"]["time_step"]["cfl"], 1.0);
    EXPECT_EQ(r["boundaries"][0]["inside"], true);
    EXPECT_TRUE(r["effects"].empty());  // effects are opt-in
}

TEST(SceneOverrides, SetReplacesNestedAndArrayValues) {
    Json s = minimalScene();
    applyOverride(s, "simulation.end_time=0.25", "<test>");
    applyOverride(s, "fluid.blocks[0].max=[0.05,0.05]", "<test>");
    applyOverride(s, "effects.xsph.epsilon=0.01", "<test>");
    EXPECT_EQ(s["simulation"]["end_time"], 0.25);
    EXPECT_EQ(s["fluid"]["blocks"][0]["max"][0], 0.05);
    EXPECT_EQ(s["effects"]["xsph"]["epsilon"], 0.01);
    EXPECT_THROW(applyOverride(s, "fluid.blocks[3].max=[1,1]", "<test>"), SceneError);
    EXPECT_THROW(applyOverride(s, "no_equals_sign", "<test>"), SceneError);
}

TEST(ShippedScenes, AllValidate) {
    for (const char* f : {"hydrostatic_2d.json", "hydrostatic_3d.json", "dam_break_2d.json", "dam_break_3d.json",
                          "bench/dam_break_118k.json", "bench/dam_break_118k_micropolar.json"})
        EXPECT_NO_THROW(loadScene(test::sourcePath(std::string("assets/scenes/") + f))) << f;
}

// The CLI exits non-zero and prints the path for a bad scene.
TEST(Cli, BadSceneExitsNonZeroWithMessage) {
    const test::ScratchDir work("cli_bad_scene");
    const std::string out = (work / "cli_err.txt").string();
    const std::string cmd = std::string(SWIRL_BINARY) + " check " + test::sourcePath("tests/data/bad_unknown_key.json") +
                            " >/dev/null 2>" + out;
    const int status = std::system(cmd.c_str());
    EXPECT_NE(status, 0);
    std::ifstream in(out);
    std::string msg((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(msg.find("simulation.particle_radus: unknown key; did you mean 'particle_radius'?"), std::string::npos) << msg;
}

// docs/scene_format.md's parameter table is generated (scripts/update_params_table.sh); a parameter added,
// renamed or given a new default without regenerating it leaves the manual wrong.
TEST(SceneFormatDoc, ParameterTableMatchesTheRegistry) {
    const std::string path = std::string(SWIRL_SOURCE_DIR) + "/docs/scene_format.md";
    std::ifstream in(path);
    ASSERT_TRUE(in) << path;
    std::string line, table;
    bool inside = false, found = false;
    while (std::getline(in, line)) {
        if (line.rfind("<!-- params:end", 0) == 0) inside = false;
        if (inside) table += line + "\n";
        if (line.rfind("<!-- params:begin", 0) == 0) inside = found = true;
    }
    ASSERT_TRUE(found) << path << " has no <!-- params:begin --> marker";
    EXPECT_EQ(table, formatParameters(true)) << path << " is stale: run scripts/update_params_table.sh";
}

// Issue 20: defects a new user hit.
namespace {

std::string errorOfText(const std::string& text) {
    try {
        parseSceneText(text, "scene.json");
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(SceneErrors, DuplicateKeyNamesTheFileAndTheJsonPath) {
    EXPECT_NE(errorOfText(R"({"effects": {"gravity": {"g": [0, -9.81]}, "gravity": {"g": [0, -1]}}})")
                  .find("scene.json: effects.gravity: duplicate key"), std::string::npos);
    EXPECT_NE(errorOfText(R"({"name": "a", "name": "b"})").find("scene.json: name: duplicate key"), std::string::npos);
    EXPECT_NE(errorOfText(R"({"fluid": {"blocks": [{"min": [0, 0]}, {"min": [0, 0], "max": [1, 1], "min": [1, 1]}]}})")
                  .find("scene.json: fluid.blocks[1].min: duplicate key"), std::string::npos);
    EXPECT_NE(errorOfText(R"({"a": [[1, 2], {"x": 1}, [{"y": 1, "y": 2}]]})").find("scene.json: a[2][0].y: duplicate key"),
              std::string::npos);
    // The same key in different objects is no duplicate.
    EXPECT_EQ(errorOfText(R"({"fluid": {"blocks": [{"min": [0, 0]}, {"min": [1, 1]}]}, "min": 1})"), "");
    // Syntax errors still name the line and column.
    EXPECT_NE(errorOfText("{\n  \"a\": 1,\n  \"b\" 2\n}").find("scene.json: malformed JSON: parse error at line 3, column"),
              std::string::npos);
}

TEST(SceneErrors, DuplicateKeyInASetValueNamesTheOverrideAndThePath) {
    Json s = minimalScene();
    try {
        applyOverride(s, R"(effects.gravity={"g": [0, -1], "g": [0, -2]})", "scene.json");
        FAIL() << "no error";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("scene.json: --set 'effects.gravity={\"g\": [0, -1], \"g\": [0, -2]}': "
                                             "effects.gravity.g: duplicate key"),
                  std::string::npos)
            << e.what();
    }
    applyOverride(s, R"(effects.gravity={"g": [0, -1]})", "scene.json");  // without a duplicate: fine
    EXPECT_EQ(s["effects"]["gravity"]["g"][1], -1);
}

TEST(SceneErrors, VectorWithNonZeroZInA2DSceneIsRefused) {
    Json s = minimalScene();
    s["effects"]["gravity"]["g"] = {0, -9.81, 0.5};
    EXPECT_NE(errorOf(s).find("<test>: effects.gravity.g: a 2D scene lives in the z = 0 plane: z must be 0 in 2D, got "
                              "[0,-9.81,0.5]"),
              std::string::npos)
        << errorOf(s);
    s = minimalScene();
    s["fluid"]["blocks"][0]["velocity"] = {1, 0, -2};
    EXPECT_NE(errorOf(s).find("<test>: fluid.blocks[0].velocity: a 2D scene lives in the z = 0 plane: z must be 0 in 2D"),
              std::string::npos)
        << errorOf(s);
    // z = 0 is the plane itself (every default is written so): accepted, and it is what 2 numbers give.
    s = minimalScene();
    s["effects"]["gravity"]["g"] = {0, -9.81, 0};
    EXPECT_EQ(errorOf(s), "");
}

TEST(SceneErrors, TorqueInA2DSceneTurnsAboutZOnly) {
    Json s = minimalScene();
    s["effects"]["micropolar"]["torque"] = {0, 0, 2.0};  // about z: the only torque a 2D ω feels
    EXPECT_EQ(errorOf(s), "");
    s["effects"]["micropolar"]["torque"] = {1.0, 0, 0};
    EXPECT_NE(errorOf(s).find("<test>: effects.micropolar.torque: a 2D scene rotates about z only"), std::string::npos)
        << errorOf(s);
    s = minimalScene();
    s["effects"]["emitter"] = {{"centre", {0.1, 0.1}}, {"half_size", {0.05, 0.05, 0.05}}};
    EXPECT_NE(errorOf(s).find("<test>: effects.emitter.half_size: expected 2 half extents"), std::string::npos)
        << errorOf(s);
}

TEST(SceneFluidBlocks, RemovedLatticePointsAreCountedByTheirReason) {
    // Block [0, 0.3] × [0, 0.1] at r = 0.01 (15 × 5 points) in a tank [0, 0.2] × [0, 0.4] with an obstacle
    // [0.1, 0.14] × [0, 0.04]: the 25 points at x > 0.2 are outside the tank; the point x = 0.19 is 0.01 from
    // the tank's right face, more than r/2: kept; the obstacle holds 2 × 2 points plus its r/2 margin.
    Json s = minimalScene();
    s["fluid"]["blocks"][0] = {{"min", {0, 0}}, {"max", {0.3, 0.1}}};
    s["boundaries"][0]["max"] = {0.2, 0.4};
    s["boundaries"].push_back({{"min", {0.1, 0.0}}, {"max", {0.14, 0.04}}, {"inside", false}});
    const BuiltScene b = test::buildFromJson(s);
    EXPECT_EQ(b.removedOutsideTanks, 25u);
    EXPECT_EQ(b.removedInsideWalls, 4u);
    EXPECT_EQ(b.removedInsideBodies, 0u);
    EXPECT_EQ(b.simulation->fluid().size(), 75u - 25u - 4u);
}

TEST(SceneFluidBlocks, EveryPointOutsideTheTankIsReportedAsOutside) {
    Json s = minimalScene();
    s["fluid"]["blocks"][0] = {{"min", {0.3, 0}}, {"max", {0.4, 0.1}}};  // beside the tank [0, 0.2]²
    const std::string e = errorOf(s);
    EXPECT_NE(e.find("(lattice points: 25 outside the tanks, 0 inside walls or obstacles, 0 inside rigid bodies)"),
              std::string::npos)
        << e;
}

namespace {

// The scene of the report: two 2D blocks overlapping in [0.1, 0.2]², in a tank, under gravity.
Json overlappingBlocks(double secondMin) {
    Json s = Json::parse(R"({
      "simulation": { "dimension": 2, "particle_radius": 0.01 },
      "fluid": { "blocks": [ { "min": [0, 0], "max": [0.2, 0.2] } ] },
      "boundaries": [ { "min": [0, 0], "max": [0.4, 0.4] } ],
      "effects": { "gravity": {} }
    })");
    s["fluid"]["blocks"].push_back({{"min", {secondMin, secondMin}}, {"max", {secondMin + 0.2, secondMin + 0.2}}});
    return s;
}

double smallestDistance(const ParticleStore& fluid) {
    const Vec3* x = fluid.get<Vec3>("x").data();
    double d = 1e300;
    for (std::size_t i = 0; i < fluid.size(); ++i)
        for (std::size_t j = i + 1; j < fluid.size(); ++j) d = std::min(d, double((x[i] - x[j]).norm()));
    return d;
}

}  // namespace

TEST(SceneFluidBlocks, OverlappingBlocksGiveTheParticleCountOfTheirUnion) {
    // 10 × 10 lattice points each at r = 0.01, 5 × 5 of them shared: 175, each once.
    BuiltScene s = test::buildFromJson(overlappingBlocks(0.1));
    EXPECT_EQ(s.simulation->fluid().size(), 175u);
    EXPECT_NEAR(smallestDistance(s.simulation->fluid()), 0.02, 1e-6);  // one lattice spacing, no doubled points
    // A second block off the first's lattice (by a quarter spacing): its points inside the first are dropped too.
    BuiltScene off = test::buildFromJson(overlappingBlocks(0.105));
    EXPECT_EQ(off.simulation->fluid().size(), 175u);
    EXPECT_GE(smallestDistance(off.simulation->fluid()), 0.9 * 0.02);
    // Blocks that only touch keep every point, as before.
    BuiltScene touching = test::buildFromJson(overlappingBlocks(0.2));
    EXPECT_EQ(touching.simulation->fluid().size(), 200u);
}

TEST(SceneFluidBlocks, OverlappingBlocksRunStably) {
    // Before the fix the doubled points blew up at step 13 (swirl run: exit 5, speed blow-up). Now the run
    // passes the guard swirl run applies, until the upper block has fallen onto the floor.
    BuiltScene s = test::buildFromJson(overlappingBlocks(0.1));
    Simulation& sim = *s.simulation;
    StepGuardSettings gs;
    gs.closedDomain = s.closedDomain;
    gs.maxSpeed = blowUpSpeed(sceneSpeedScale(sim, s.rigid));
    StepGuard guard(gs);
    while (sim.time() < 0.3) {
        sim.step(0.3);
        const GuardViolation v = guard.check(sim);
        ASSERT_FALSE(v) << "step " << v.step << ", t = " << v.time << " s: " << v.quantity;
    }
    // The same union written as three blocks that do not overlap: the same particles.
    Json split = overlappingBlocks(0.1);
    split["fluid"]["blocks"] = Json::array({{{"min", {0, 0}}, {"max", {0.2, 0.2}}},
                                            {{"min", {0.2, 0.1}}, {"max", {0.3, 0.3}}},
                                            {{"min", {0.1, 0.2}}, {"max", {0.2, 0.3}}}});
    EXPECT_EQ(test::buildFromJson(split).simulation->fluid().size(), sim.fluid().size());
}

// A 2D motor turns about z; the axis a user writes for it, [0, 0, 1] included, must not trip the 2D vector
// check (z must be 0 for positions and velocities, not for a hinge axis).
TEST(SceneBodies, A2DMotorAcceptsTheZAxis) {
    Json s = minimalScene();
    s["rigid_bodies"] = Json::array({{{"name", "paddle"}, {"shape", "box"}, {"type", "motor"},
                                      {"position", {0.15, 0.15}}, {"size", {0.02, 0.06}}, {"density", 1000},
                                      {"motor", {{"axis", {0, 0, 1}}, {"rpm", 60}}}}});
    EXPECT_EQ(errorOf(s), "");
}

// The fluid lattice's planes are tested for walls and bodies in parallel and appended in plane order: the
// starting particles (positions, order, and the counts of points left out) must not depend on the thread count.
// The paper-scale river starts with its channel full over a static mesh bed, so the bed's ray-cast inside test
// removes points (run here at r = 1 cm: ~10k particles instead of 12M).
TEST(SceneSetUp, StartingParticlesDoNotDependOnTheThreadCount) {
    auto build = [](int threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
        return test::buildShipped("assets/scenes/paper_scale/river_12m.json", {"simulation.particle_radius=0.01"});
    };
    const BuiltScene one = build(1), three = build(3);
    const auto& x1 = one.simulation->fluid().get<Vec3>("x");
    const auto& x3 = three.simulation->fluid().get<Vec3>("x");
    ASSERT_GT(x1.size(), 1000u);
    ASSERT_EQ(x1.size(), x3.size());
    EXPECT_GT(one.removedInsideBodies, 0u);  // the bed removed points: the inside test ran
    EXPECT_EQ(one.removedInsideBodies, three.removedInsideBodies);
    EXPECT_EQ(one.removedInsideWalls, three.removedInsideWalls);
    EXPECT_EQ(0, std::memcmp(x1.data(), x3.data(), x1.size() * sizeof(Vec3)));
}
