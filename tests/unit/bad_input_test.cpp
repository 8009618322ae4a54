// The bad-input suite: each case is a scene under tests/data/bad/ (or a valid scene in a bad
// situation) that `swirl run` must refuse with a non-zero exit and a message naming the file, the JSON path
// and what was expected, without writing anything that could be mistaken for output.
#include "cli_process.h"
#include "test_util.h"

#include "app/run/checkpoint.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>

namespace fs = std::filesystem;
using namespace swirl;

namespace {

// What the case does to the output location before the run.
enum class Setup {
    None,               // --out names a fresh directory
    OutParentIsFile,    // --out names a directory below a regular file
    FrameNameOccupied,  // a directory sits where frame 2's file goes
    FileSizeLimit,      // RLIMIT_FSIZE below one frame's size: a full disk on the first frame
};

struct BadInput {
    std::string name;                    // test name; also the scene file stem unless `scene` is given
    std::vector<std::string> fragments;  // each must appear in the output, in full
    std::string scene = "";              // scene file under tests/data/bad/ (default: name + ".json")
    std::vector<std::string> extraArgs = {};
    int exitCode = 2;                    // 2: bad scene or unwritable output, 4: a write failed mid-run
    Setup setup = Setup::None;
    std::vector<std::string> outputsKept = {};  // what may be in the output directory afterwards
};

// gtest prints the parameter into the ctest name: the case, not the struct's bytes.
void PrintTo(const BadInput& c, std::ostream* os) { *os << c.name; }

// `at(file, path, expected)`: the message line "…/bad/NAME.json: PATH: EXPECTED".
std::string at(const std::string& file, const std::string& path, const std::string& expected) {
    return "bad/" + file + ".json: " + path + ": " + expected;
}

std::vector<BadInput> cases() {
    return {
        {"malformed_json", {"bad/malformed_json.json: malformed JSON: parse error at line 3"}},
        {"top_level_array", {at("top_level_array", "(top level)", "expected an object")}},
        {"missing_scene_file", {"bad/no_such_scene.json: cannot open the scene file"}, "no_such_scene.json"},
        {"unknown_key", {at("unknown_key", "simulation.particle_radus", "unknown key; did you mean 'particle_radius'?")}},
        {"wrong_type", {at("wrong_type", "simulation.particle_radius", "expected a number in (0, 10] m, got the string \"0.02\"")}},
        {"wrong_type_bool", {at("wrong_type_bool", "boundaries[0].inside", "expected true or false, got the number 1")}},
        {"bad_choice", {at("bad_choice", "simulation.pressure.iteration", "expected one of \"cg\", \"bounded_cg\", \"jacobi\", got \"gauss_seidel\"")}},
        {"zero_particle_radius", {at("zero_particle_radius", "simulation.particle_radius", "expected a number in (0, 10] m, got 0")}},
        {"negative_body_radius", {at("negative_body_radius", "rigid_bodies[0].radius", "expected a number in (0, 10000] m, got -0.05")}},
        {"zero_fluid_density", {at("zero_fluid_density", "fluid.density", "expected a number in (0, 100000] kg/m³, got 0")}},
        {"negative_body_density", {at("negative_body_density", "rigid_bodies[0].density", "expected a number in [0, 1e+06] kg/m³, got -500")}},
        {"negative_body_mass", {at("negative_body_mass", "rigid_bodies[0].mass", "expected a number in [0, 1e+09] kg, got -2")}},
        {"dynamic_without_mass", {at("dynamic_without_mass", "rigid_bodies[0]", "a dynamic body needs exactly one of density (kg/m³) and mass (kg)")}},
        {"zero_box_size", {at("zero_box_size", "rigid_bodies[0].size", "every edge length must be positive")}},
        {"transfer_below_minus_nu", {at("transfer_below_minus_nu", "effects.micropolar.transfer", "the second law of thermodynamics needs transfer ≥ −viscosity")}},
        {"theta_zero", {at("theta_zero", "effects.micropolar.inertia", "expected a number in (0, 1e+06] m², got 0")}},
        {"theta_negative", {at("theta_negative", "effects.micropolar.inertia", "expected a number in (0, 1e+06] m², got -1")}},
        {"empty_fluid", {at("empty_fluid", "fluid.blocks", "the scene has no fluid block")}},
        {"fluid_outside_domain", {at("fluid_outside_domain", "fluid.blocks[1]", "the block must lie inside simulation.domain")}},
        {"fluid_outside_tank", {at("fluid_outside_tank", "fluid.blocks", "every fluid particle lies inside a wall, obstacle or body")}},
        {"block_min_above_max", {at("block_min_above_max", "fluid.blocks[0]", "max must be greater than min in every coordinate")}},
        {"block_thinner_than_particle", {at("block_thinner_than_particle", "fluid.blocks[0]", "the block is thinner than one particle diameter")}},
        {"block_missing_max", {at("block_missing_max", "fluid.blocks[0].max", "missing; expected an array of 2 or 3 numbers m")}},
        {"time_step_min_above_max", {at("time_step_min_above_max", "simulation.time_step", "min (0.01 s) is larger than max (0.001 s)")}},
        {"min_iterations_above_max", {at("min_iterations_above_max", "simulation.pressure.min_iterations", "is larger than max_iterations")}},
        {"dimension_four", {at("dimension_four", "simulation.dimension", "expected an integer in [2, 3], got 4")}},
        {"vector3_in_2d", {at("vector3_in_2d", "fluid.blocks[0].min", "a 2D scene lives in the z = 0 plane")}},
        {"gravity_z_in_2d", {at("gravity_z_in_2d", "effects.gravity.g", "a 2D scene lives in the z = 0 plane: z must be 0 in 2D, got [0,-9.81,0.5]")}},
        {"duplicate_key", {at("duplicate_key", "effects.gravity", "duplicate key")}},
        {"duplicate_key_in_set", {"bad/valid_small_2d.json: --set 'effects.gravity={\"g\":[0,-1],\"g\":[0,-2]}': effects.gravity.g: duplicate key"},
         "valid_small_2d.json", {"--set", "effects.gravity={\"g\":[0,-1],\"g\":[0,-2]}"}},
        {"vector2_in_3d", {at("vector2_in_3d", "fluid.blocks[0].max", "expected 3 numbers in a 3D scene, got 2")}},
        {"rotation_2d_about_x", {at("rotation_2d_about_x", "rigid_bodies[0].rotation", "a 2D scene rotates about z only")}},
        {"cylinder_in_2d", {at("cylinder_in_2d", "rigid_bodies[0].shape", "2D scenes take \"box\", \"sphere\" (a disc) and \"plane\"")}},
        {"duplicate_body_names", {at("duplicate_body_names", "rigid_bodies[1].name", "two bodies are named 'box'")}},
        {"motor_on_static_body", {at("motor_on_static_body", "rigid_bodies[0].motor", "only bodies of type \"motor\" take a motor block")}},
        {"lid_on_open_tank", {at("lid_on_open_tank", "boundaries[0].lid_velocity", "only a closed tank (inside: true, open_top: false) has a lid")}},
        {"no_slip_unknown_wall", {at("no_slip_unknown_wall", "effects.no_slip_walls.walls[0].side", "expected one of \"left\", \"right\", \"bottom\", \"top\", \"back\", \"front\", got \"ceiling\"")}},
        {"no_slip_non_tangential", {at("no_slip_non_tangential", "effects.no_slip_walls.walls[0].velocity", "a wall moves along its face: the y component of the top wall's velocity must be 0")}},
        {"no_slip_front_in_2d", {at("no_slip_front_in_2d", "effects.no_slip_walls.walls[0].side", "a 2D scene has left, right, bottom and top walls; got \"front\"")}},
        {"no_slip_no_such_boundary", {at("no_slip_no_such_boundary", "effects.no_slip_walls.boundary", "no boundaries[2]: the scene has 1 boundaries")}},
        {"no_slip_obstacle", {at("no_slip_obstacle", "effects.no_slip_walls.boundary", "boundaries[1] is an obstacle (inside: false)")}},
        {"no_slip_without_box", {at("no_slip_without_box", "effects.no_slip_walls.boundary", "no-slip walls are the faces of a box tank, and the scene has no boundaries")}},
        {"mesh_without_file", {at("mesh_without_file", "rigid_bodies[0].mesh", "a \"mesh\" body needs a mesh file")}},
        {"missing_mesh", {at("missing_mesh", "rigid_bodies[0].mesh", "mesh file "), "bad/meshes/no_such_mesh.obj not found"}},
        {"empty_mesh", {at("empty_mesh", "rigid_bodies[0].mesh", "body 'thing': "), "bad/meshes/empty.obj: cannot read the mesh"}},
        {"unreadable_mesh", {at("unreadable_mesh", "rigid_bodies[0].mesh", "body 'thing': "), "bad/meshes/garbage.ply: cannot read the mesh"}},
        {"mesh_is_directory", {at("mesh_is_directory", "rigid_bodies[0].mesh", ""), "bad/meshes is not a regular file; expected a mesh file"}},
        {"open_mesh_dynamic", {at("open_mesh_dynamic", "rigid_bodies[0].mesh", "body 'lidless': "), "a dynamic body needs a closed mesh"}},
        {"omega_vdb_without_micropolar", {at("omega_vdb_without_micropolar", "outputs.vdb.omega", "")}},
        {"bad_override_index", {"bad/valid_small_2d.json: --set 'fluid.blocks[3].max=[1,1]': fluid.blocks has no element 3"},
         "valid_small_2d.json", {"--set", "fluid.blocks[3].max=[1,1]"}},
        // Probes (outputs.probes): names are CSV columns, a wall sensor needs a wall, the experiment a file.
        {"probe_duplicate_name", {at("valid_small_2d", "outputs.probes.gauges.lines[0].name", "another probe is already called \"a\"")},
         "valid_small_2d.json", {"--set", "outputs.probes={\"pressure\":{\"points\":[{\"name\":\"a\",\"position\":[0.1,0.1]}]},"
                                          "\"gauges\":{\"lines\":[{\"name\":\"a\",\"position\":[0.1,0],\"height\":0.3}]}}"}},
        {"probe_name_with_comma", {at("valid_small_2d", "outputs.probes.forces.regions[0].name", "a probe name must be non-empty, without commas")},
         "valid_small_2d.json", {"--set", "outputs.probes.forces.regions=[{\"name\":\"x,y\",\"min\":[0,0],\"max\":[1,1]}]"}},
        {"probe_face_without_normal", {at("valid_small_2d", "outputs.probes.pressure.points[0].normal", "a sensor face (size > 0) needs its normal")},
         "valid_small_2d.json", {"--set", "outputs.probes.pressure.points=[{\"name\":\"a\",\"position\":[0.1,0],\"size\":0.04}]"}},
        {"probe_wall_sensor_off_wall", {at("valid_small_2d", "outputs.probes.pressure.points[0]",
                                           "size > 0 makes \"a\" a wall sensor, but no wall or body surface lies under its face")},
         "valid_small_2d.json", {"--set", "outputs.probes.pressure.points=[{\"name\":\"a\",\"position\":[0.2,0.2],\"normal\":[0,1],\"size\":0.04}]"}},
        {"probe_experiment_missing", {at("valid_small_2d", "outputs.probes.experiment", "file "), "bad/no_such.csv not found (paths are relative to the scene file)"},
         "valid_small_2d.json", {"--set", "outputs.probes.experiment=\"no_such.csv\""}},
        // Output failures: a valid scene where its outputs cannot go.
        {"out_dir_parent_is_file", {"cannot create output directory ", "/regular_file/out: Not a directory"},
         "valid_small_2d.json", {}, 2, Setup::OutParentIsFile},
        {"disk_full_first_frame", {"error: cannot write ", "/out/particles.0001.ply: File too large"},
         "valid_small_2d.json", {}, 4, Setup::FileSizeLimit},
        // The VDB frame is streamed to its temporary file: a write failing part way must still name the file.
        {"disk_full_vdb_frame", {"error: cannot write ", "/out/fluid.0001.vdb: File too large"},
         "valid_small_2d.json", {"--set", "outputs={\"vdb\":{}}"}, 4, Setup::FileSizeLimit},
        {"frame_name_occupied", {"error: cannot rename ", "/out/particles.0002.ply: Is a directory",
                                 "the 1 frames written so far are kept in "},
         "valid_small_2d.json", {}, 4, Setup::FrameNameOccupied, {"particles.0001.ply", "particles.0002.ply"}},
    };
}

class BadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputTest, FailsWithAClearMessageAndWritesNothingMistakableForOutput) {
    const BadInput& c = GetParam();
    const fs::path work = test::scratchPath("bad_input_" + c.name);
    fs::remove_all(work);
    fs::create_directories(work);
    fs::path out = work / "out";
    if (c.setup == Setup::OutParentIsFile) {
        std::ofstream(work / "regular_file") << "not a directory\n";
        out = work / "regular_file" / "out";
    }
    if (c.setup == Setup::FrameNameOccupied) fs::create_directories(out / "particles.0002.ply" / "occupant");

    const std::string scene = test::sourcePath("tests/data/bad/" + (c.scene.empty() ? c.name + ".json" : c.scene));
    std::vector<std::string> args = {"run", scene, "--out", out.string(), "--quiet", "--end-time", "0.1"};
    args.insert(args.end(), c.extraArgs.begin(), c.extraArgs.end());
    // 1 KiB: below one frame of valid_small_2d (81 particles × 32 bytes + header), above the empty write probe.
    const long sizeLimit = c.setup == Setup::FileSizeLimit ? 1024 : -1;
    const test::ProcessResult r = test::runSwirl(args, work / "output.txt", sizeLimit);

    EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal << "; output:\n" << r.output;
    EXPECT_EQ(r.exitCode, c.exitCode) << "output:\n" << r.output;
    for (const std::string& f : c.fragments) {
        EXPECT_NE(r.output.find(f), std::string::npos) << "expected the message to contain\n  " << f << "\ngot:\n" << r.output;
    }

    // Nothing that could be mistaken for output: no output directory at all for a refused scene, and
    // after a failed write only the complete frames written before it (and no temporaries).
    if (c.setup == Setup::None) {
        EXPECT_FALSE(fs::exists(out)) << out << " was created for a scene that was refused";
    }
    std::vector<std::string> kept = c.outputsKept;
    std::sort(kept.begin(), kept.end());
    if (c.setup == Setup::OutParentIsFile) {
        EXPECT_EQ(test::listDirectory(work), (std::vector<std::string>{"output.txt", "regular_file"}));
    } else {
        EXPECT_EQ(test::listDirectory(out), kept) << "in " << out;
    }
    if (c.setup == Setup::FrameNameOccupied) {
        EXPECT_EQ(test::listDirectory(out / "particles.0002.ply"), std::vector<std::string>{"occupant"});
        EXPECT_GT(fs::file_size(out / "particles.0001.ply"), 1000u);  // a complete frame
    }
    if (!HasFailure()) fs::remove_all(work);
}

INSTANTIATE_TEST_SUITE_P(Cases, BadInputTest, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BadInput>& info) { return info.param.name; });

TEST(BadInputSuite, HasAtLeastTwentyCasesAndEveryBadSceneFileIsUsed) {
    const auto all = cases();
    EXPECT_GE(all.size(), 20u);
    for (auto& e : fs::directory_iterator(test::sourcePath("tests/data/bad"))) {
        if (e.path().extension() != ".json") continue;
        const std::string file = e.path().filename().string();
        const bool used = std::any_of(all.begin(), all.end(), [&](const BadInput& c) {
            return (c.scene.empty() ? c.name + ".json" : c.scene) == file;
        });
        EXPECT_TRUE(used) << file << " is not in the table";
    }
}

}  // namespace

// Bad checkpoints: `swirl resume` refuses a checkpoint of another scene, of another format or swirl version,
// a truncated, corrupt or foreign file, with exit 2 and a message naming the file, and writes nothing.
namespace {

struct CheckpointCase {
    fs::path work, out, scene;
    std::vector<std::string> overrides = {"simulation.particle_radius=0.008"};
};

// A short finished run with a checkpoint every 5 steps (the last two are kept).
CheckpointCase makeCheckpointedRun(const std::string& name, bool copyScene = false) {
    CheckpointCase c;
    c.work = test::scratchPath("bad_checkpoint_" + name);
    fs::remove_all(c.work);
    fs::create_directories(c.work);
    c.out = c.work / "out";
    c.scene = test::sourcePath("assets/scenes/dam_break_2d.json");
    if (copyScene) {
        fs::copy_file(c.scene, c.work / "scene.json");
        c.scene = c.work / "scene.json";
    }
    std::vector<std::string> args = {"run", c.scene.string(), "--end-time", "0.1", "--checkpoint-every", "5",
                                     "--threads", "1", "--quiet", "--out", c.out.string()};
    for (const std::string& o : c.overrides) args.insert(args.end(), {"--set", o});
    const test::ProcessResult r = test::runSwirl(args, c.work / "run.txt");
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return c;
}

// name → size and modification time of everything in `dir`.
std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> snapshot(const fs::path& dir) {
    std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> s;
    for (auto& e : fs::directory_iterator(dir)) s[e.path().filename().string()] = {fs::file_size(e.path()), fs::last_write_time(e.path())};
    return s;
}

void expectRefused(const CheckpointCase& c, const std::vector<std::string>& args, const std::string& fragment) {
    const auto before = snapshot(c.out);
    const test::ProcessResult r = test::runSwirl(args, c.work / "resume.txt");
    EXPECT_EQ(r.signal, 0) << r.output;
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.output.find(fragment), std::string::npos) << "expected the message to contain\n  " << fragment << "\ngot:\n" << r.output;
    EXPECT_EQ(snapshot(c.out), before) << "resume wrote into " << c.out << " although it refused the checkpoint";
}

// A checkpoint of the case's scene at step 1, with a header of our choosing.
fs::path writeCheckpointWith(const CheckpointCase& c, const CheckpointHeader& h) {
    const Json resolved = loadScene(c.scene.string(), c.overrides);
    BuiltScene s = buildScene(resolved, c.scene.string());
    s.simulation->step();
    RunProgress p;
    p.run = {{"scene", c.scene.string()}, {"overrides", c.overrides}, {"end_time", 0.1}, {"summary", ""}, {"checkpoint_every", 5}};
    p.frame = 1;
    const fs::path path = c.out / "checkpoint.999999999.swck";
    std::ofstream(path, std::ios::binary) << encodeCheckpoint(h, p, *s.simulation);
    return path;
}

}  // namespace

TEST(BadCheckpoint, FromAnotherSceneIsRefused) {
    const CheckpointCase c = makeCheckpointedRun("another_scene");
    expectRefused(c, {"resume", c.out.string(), "--scene", test::sourcePath("assets/scenes/hydrostatic_2d.json")},
                  "written for another scene");
    if (!::testing::Test::HasFailure()) fs::remove_all(c.work);
}

TEST(BadCheckpoint, SceneFileChangedSinceIsRefused) {
    const CheckpointCase c = makeCheckpointedRun("scene_changed", true);
    Json scene = readSceneFile(c.scene.string());
    scene["fluid"]["density"] = 998.0;
    std::ofstream(c.scene) << scene.dump(2);
    expectRefused(c, {"resume", c.out.string()}, "written for another scene");
    if (!::testing::Test::HasFailure()) fs::remove_all(c.work);
}

TEST(BadCheckpoint, FromAnotherSwirlVersionIsRefused) {
    CheckpointCase c = makeCheckpointedRun("another_version");
    CheckpointHeader h;
    h.version = "0.0.0-other";
    h.sceneHash = sceneHash(loadScene(c.scene.string(), c.overrides));
    h.threads = 1;
    const fs::path file = writeCheckpointWith(c, h);
    expectRefused(c, {"resume", file.string()}, file.string() + ": checkpoint written by swirl 0.0.0-other, this is swirl");
    if (!::testing::Test::HasFailure()) fs::remove_all(c.work);
}

TEST(BadCheckpoint, FromAnotherFormatVersionIsRefused) {
    CheckpointCase c = makeCheckpointedRun("another_format");
    CheckpointHeader h;
    h.format = kCheckpointFormat + 1;
    h.sceneHash = sceneHash(loadScene(c.scene.string(), c.overrides));
    const fs::path file = writeCheckpointWith(c, h);
    // The newest checkpoint of the directory is the one resume picks.
    expectRefused(c, {"resume", c.out.string()},
                  file.string() + ": checkpoint format " + std::to_string(kCheckpointFormat + 1) + ", this swirl");
    if (!::testing::Test::HasFailure()) fs::remove_all(c.work);
}

TEST(BadCheckpoint, TruncatedFileIsRefused) {
    const CheckpointCase c = makeCheckpointedRun("truncated");
    const fs::path file = findCheckpoint(c.out.string());
    fs::resize_file(file, fs::file_size(file) / 2);
    expectRefused(c, {"resume", c.out.string()}, file.string() + ": truncated or damaged checkpoint");
    if (!::testing::Test::HasFailure()) fs::remove_all(c.work);
}

TEST(BadCheckpoint, CorruptFileIsRefused) {
    const CheckpointCase c = makeCheckpointedRun("corrupt");
    const fs::path file = findCheckpoint(c.out.string());
    {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        const std::streamoff at = std::streamoff(fs::file_size(file) / 2);
        f.seekg(at);
        const char byte = char(f.get());
        f.seekp(at);
        f.put(char(byte ^ 0x5a));
    }
    expectRefused(c, {"resume", file.string()}, file.string() + ": corrupt checkpoint (checksum mismatch)");
    if (!::testing::Test::HasFailure()) fs::remove_all(c.work);
}

TEST(BadCheckpoint, ForeignFileIsRefused) {
    const CheckpointCase c = makeCheckpointedRun("foreign");
    expectRefused(c, {"resume", (c.out / "particles.0001.ply").string()}, "particles.0001.ply: not a swirl checkpoint");
    expectRefused(c, {"resume", c.work.string()}, c.work.string() + ": no checkpoint.*.swck in this directory");
    if (!::testing::Test::HasFailure()) fs::remove_all(c.work);
}
