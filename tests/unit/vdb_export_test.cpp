// OpenVDB exports and previews: the surface encloses the particles and the right volume, the files read back
// with the documented names, classes and transforms, `vel` reproduces a uniform flow, failed writes leave nothing.
#include "app/render/preview.h"
#include "app/output/file_util.h"
#include "app/render/parallel_encoded_grid.h"
#include "app/render/vdb_export.h"
#include "cli_process.h"
#include "test_util.h"

#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetMeasure.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <sys/wait.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

using namespace swirl;
namespace fs = std::filesystem;

namespace {

constexpr double kRadius = 0.01;  // m
const bool kVdbReady = (openvdb::initialize(), true);  // reading files needs the grid types registered

// Particle arrays a ParticleView points into.
struct Particles {
    std::vector<Vec3> x, v, omega;
    std::vector<Real> density;
    ParticleView view(bool withOmega = false) const {
        ParticleView p;
        p.size = x.size();
        p.position = x.data();
        p.velocity = v.data();
        p.omega = withOmega ? omega.data() : nullptr;
        p.density = density.data();
        p.radius = kRadius;
        p.restDensity = 1000;
        p.mass = 1000 * std::pow(2 * kRadius, 3);
        return p;
    }
    void add(const Vec3d& pos, const Vec3d& vel = Vec3d::Zero()) {
        x.push_back(pos.cast<Real>());
        v.push_back(vel.cast<Real>());
        omega.push_back(Vec3(Real(0.1 * x.size()), 0, Real(-1)));
        density.push_back(Real(1000 + x.size() % 7));
    }
};

// A resting block: nx·ny·nz particles on the lattice of spacing 2r, the block's faces r beyond the outer centres.
Particles block(int nx, int ny, int nz, const Vec3d& lo = Vec3d(0.013, -0.021, 0.007)) {
    Particles p;
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j)
            for (int k = 0; k < nz; ++k) p.add(lo + kRadius * Vec3d(1 + 2 * i, 1 + 2 * j, 1 + 2 * k));
    return p;
}

float phiAt(const openvdb::FloatGrid& g, const Vec3d& x) {
    return openvdb::tools::BoxSampler::sample(g.tree(), g.transform().worldToIndex(openvdb::Vec3d(x[0], x[1], x[2])));
}

// The active voxels of `a` whose value (bit for bit) or state differs in `b`.
std::size_t differingVoxels(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b) {
    std::size_t differ = 0;
    auto acc = b.getConstAccessor();
    for (auto v = a.cbeginValueOn(); v; ++v) {
        const float x = *v, y = acc.getValue(v.getCoord());
        differ += std::memcmp(&x, &y, sizeof x) != 0 || !acc.isValueOn(v.getCoord());
    }
    return differ;
}

fs::path freshDir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("swirl_vdb_test_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

}  // namespace

TEST(VdbSurface, EveryParticleCentreIsInsideAndPointsTwoVoxelsBeyondTheOutermostAreOutside) {
    Particles p = block(10, 8, 6);
    const Vec3d droplet(0.5, 0.3, 0.2);  // a lone particle far from the block keeps its own sphere
    p.add(droplet);
    const SurfaceSettings s;
    const auto surface = buildSurface(p.view(), s);
    for (const Vec3& x : p.x) EXPECT_LT(phiAt(*surface, x.cast<double>()), 0.f) << x.transpose();

    // Two voxels beyond the outermost centres along each face normal, over the whole face.
    const double beyond = 2 * s.voxelSizeFor(kRadius);
    Vec3d lo = Vec3d::Constant(1e9), hi = Vec3d::Constant(-1e9);
    for (std::size_t i = 0; i + 1 < p.x.size(); ++i) lo = lo.cwiseMin(p.x[i].cast<double>()), hi = hi.cwiseMax(p.x[i].cast<double>());
    int tested = 0;
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side)
            for (const Vec3& x : p.x) {
                Vec3d q = x.cast<double>();
                if (q[axis] != (side ? hi[axis] : lo[axis]) || (q - droplet).norm() < 1e-9) continue;
                q[axis] += side ? beyond : -beyond;
                EXPECT_GT(phiAt(*surface, q), 0.f) << "axis " << axis << " at " << q.transpose();
                ++tested;
            }
    EXPECT_GT(tested, 2 * (10 * 8 + 8 * 6 + 10 * 6) - 1);
    for (int axis = 0; axis < 3; ++axis)
        for (double sign : {-1.0, 1.0}) {
            Vec3d q = droplet;
            q[axis] += sign * beyond;
            EXPECT_GT(phiAt(*surface, q), 0.f) << "droplet, axis " << axis;
        }
}

TEST(VdbSurface, RestingBlockEnclosesItsVolumeWithinTenPercent) {
    // 12 × 10 × 8 particles: a 0.24 × 0.20 × 0.16 m block. The level set's faces sit r beyond the outer centres
    // (the block's faces) up to the lattice ripples and the rounding of edges by the erosion and smoothing; the
    // issue allows 10 %.
    const Particles p = block(12, 10, 8);
    const auto surface = buildSurface(p.view(), SurfaceSettings{});
    const double blockVolume = 0.24 * 0.20 * 0.16;
    const double volume = openvdb::tools::levelSetVolume(*surface);
    RecordProperty("volume_ratio", std::to_string(volume / blockVolume));
    EXPECT_NEAR(volume / blockVolume, 1.0, 0.10) << "level-set volume " << volume << " m³ vs block " << blockVolume << " m³";
}

TEST(VdbSurface, MeshIsClosedOutwardAndEnclosesTheLevelSetVolume) {
    const Particles p = block(8, 8, 8);
    const auto surface = buildSurface(p.view(), SurfaceSettings{});
    const SurfaceMesh m = meshSurface(*surface, 0.0);
    ASSERT_FALSE(m.points.empty());
    // Divergence theorem: Σ over faces of (a · (b × c)) / 6 is the enclosed volume, positive for outward
    // counter-clockwise faces.
    double v = 0;
    auto P = [&](unsigned i) { return Vec3d(m.points[i][0], m.points[i][1], m.points[i][2]); };
    for (auto& t : m.triangles) v += P(t[0]).dot(P(t[1]).cross(P(t[2]))) / 6;
    for (auto& q : m.quads) v += (P(q[0]).dot(P(q[1]).cross(P(q[2]))) + P(q[0]).dot(P(q[2]).cross(P(q[3])))) / 6;
    const double ls = openvdb::tools::levelSetVolume(*surface);
    // The mesh is the linear interpolation of the same zero crossing: within 2 % of the level set's own estimate.
    EXPECT_NEAR(v / ls, 1.0, 0.02) << "mesh " << v << " m³, level set " << ls << " m³";
    const std::string ply = encodeMeshPly(m);
    EXPECT_EQ(ply.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
    const std::string obj = encodeMeshObj(m);
    EXPECT_NE(obj.find("\nf "), std::string::npos);
}

TEST(VdbFields, VelocitySampledAtParticlePositionsMatchesAUniformFlow) {
    // Jittered lattice moving uniformly: the normalised trilinear average is exact for a constant field, so the
    // only error is float rounding (relative 1e-6 of |v|; 1e-5 m/s leaves margin).
    const Vec3d u(0.3, -0.2, 0.1);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> jitter(-0.4 * kRadius, 0.4 * kRadius);
    Particles p;
    for (int i = 0; i < 12; ++i)
        for (int j = 0; j < 9; ++j)
            for (int k = 0; k < 7; ++k)
                p.add(2 * kRadius * Vec3d(i, j, k) + Vec3d(jitter(rng), jitter(rng), jitter(rng)) + Vec3d(-0.05, 0.02, 0.3), u);
    const FieldGrids g = buildFieldGrids(p.view(), 2 * kRadius, true, false, true);
    ASSERT_TRUE(g.velocity && g.density);
    EXPECT_FALSE(g.omega);
    EXPECT_EQ(g.velocity->getVectorType(), openvdb::VEC_CONTRAVARIANT_RELATIVE);
    for (const Vec3& x : p.x) {
        const openvdb::Vec3s s = openvdb::tools::BoxSampler::sample(
            g.velocity->tree(), g.velocity->transform().worldToIndex(openvdb::Vec3d(x[0], x[1], x[2])));
        EXPECT_NEAR(s[0], u[0], 1e-5);
        EXPECT_NEAR(s[1], u[1], 1e-5);
        EXPECT_NEAR(s[2], u[2], 1e-5);
    }
    // Trilinear weights sum to one per particle: the density grid integrates to the fluid volume m N / ρ0.
    double sum = 0;
    for (auto it = g.density->cbeginValueOn(); it; ++it) sum += *it;
    const double dx3 = std::pow(2 * kRadius, 3);
    EXPECT_NEAR(sum * dx3, p.x.size() * p.view().mass / 1000, 1e-4 * p.x.size() * dx3);
}

TEST(VdbFile, RoundTripHasTheDocumentedGridsClassesVectorTypesTransformAndEveryParticle) {
    Particles p = block(6, 5, 4);
    for (std::size_t i = 0; i < p.x.size(); ++i) p.v[i] = Vec3(Real(i), Real(0.5), Real(-1));  // v.x tags the particle
    VdbSettings s;
    s.enabled = s.velocity = s.omega = s.density = s.points = true;
    s.mesh = "ply";
    const fs::path dir = freshDir("roundtrip");
    const FrameInfo info{7, 0.2, "round_trip", kRadius};
    writeVdbFrame(p.view(true), s, info, dir.string());
    ASSERT_TRUE(fs::exists(dir / "fluid.0007.vdb"));
    EXPECT_TRUE(fs::exists(dir / "fluid_mesh.0007.ply"));
    EXPECT_FALSE(fs::exists(dir / "fluid.0007.vdb.tmp"));

    openvdb::io::File file((dir / "fluid.0007.vdb").string());
    file.open();
    const auto meta = file.getMetadata();
    EXPECT_EQ(meta->metaValue<openvdb::Int32>("frame"), 7);
    EXPECT_DOUBLE_EQ(meta->metaValue<double>("time"), 0.2);
    EXPECT_EQ(meta->metaValue<std::string>("scene"), "round_trip");
    EXPECT_DOUBLE_EQ(meta->metaValue<double>("particle_radius"), kRadius);
    auto grids = file.getGrids();
    file.close();
    std::map<std::string, openvdb::GridBase::Ptr> byName;
    for (auto& g : *grids) byName[g->getName()] = g;
    ASSERT_EQ(byName.size(), 5u);
    for (const char* name : {"surface", "vel", "omega", "density", "points"}) ASSERT_TRUE(byName.count(name)) << name;

    auto surface = openvdb::gridPtrCast<openvdb::FloatGrid>(byName["surface"]);
    ASSERT_TRUE(surface);
    EXPECT_EQ(surface->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_TRUE(surface->transform().isLinear());
    EXPECT_NEAR(surface->voxelSize()[0], kRadius, 1e-12);  // default: voxel = r, world space in metres
    EXPECT_NEAR(surface->background(), 3 * kRadius, 1e-7);
    EXPECT_EQ(surface->metaValue<openvdb::Int32>("frame"), 7);
    for (const char* name : {"vel", "omega"}) {
        auto g = openvdb::gridPtrCast<openvdb::Vec3SGrid>(byName[name]);
        ASSERT_TRUE(g) << name;
        EXPECT_EQ(g->getVectorType(), openvdb::VEC_CONTRAVARIANT_RELATIVE) << name;
        EXPECT_NEAR(g->voxelSize()[0], 2 * kRadius, 1e-12) << name;
    }
    auto density = openvdb::gridPtrCast<openvdb::FloatGrid>(byName["density"]);
    ASSERT_TRUE(density);
    EXPECT_EQ(density->getGridClass(), openvdb::GRID_FOG_VOLUME);

    auto points = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(byName["points"]);
    ASSERT_TRUE(points);
    EXPECT_EQ(openvdb::points::pointCount(points->tree()), p.x.size());
    auto leaf = points->tree().cbeginLeaf();
    ASSERT_TRUE(leaf);
    const auto& desc = leaf->attributeSet().descriptor();
    for (const char* a : {"P", "v", "omega", "density", "pscale"}) EXPECT_NE(desc.find(a), openvdb::points::AttributeSet::INVALID_POS) << a;
    std::vector<int> seen(p.x.size(), 0);
    // P is 16-bit fixed point within voxels of 4r: error ≤ 4r / 65535 per axis (1e-6 m here; 1e-5 leaves margin).
    const double posTol = 1e-5;
    for (; leaf; ++leaf) {
        openvdb::points::AttributeHandle<openvdb::Vec3f> P(leaf->constAttributeArray("P"));
        openvdb::points::AttributeHandle<openvdb::Vec3f> V(leaf->constAttributeArray("v"));
        openvdb::points::AttributeHandle<openvdb::Vec3f> W(leaf->constAttributeArray("omega"));
        openvdb::points::AttributeHandle<float> D(leaf->constAttributeArray("density"));
        openvdb::points::AttributeHandle<float> R(leaf->constAttributeArray("pscale"));
        for (auto idx = leaf->beginIndexOn(); idx; ++idx) {
            const openvdb::Vec3d world = points->transform().indexToWorld(P.get(*idx) + idx.getCoord().asVec3d());
            const int i = int(std::lround(V.get(*idx)[0]));
            ASSERT_GE(i, 0);
            ASSERT_LT(i, int(p.x.size()));
            ++seen[i];
            for (int a = 0; a < 3; ++a) EXPECT_NEAR(world[a], p.x[i][a], posTol);
            EXPECT_FLOAT_EQ(W.get(*idx)[0], p.omega[i][0]);
            EXPECT_FLOAT_EQ(D.get(*idx), p.density[i]);
            EXPECT_FLOAT_EQ(R.get(*idx), float(kRadius));
        }
    }
    for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], 1) << "particle " << i;
    fs::remove_all(dir);
}

// outputs.vdb.half_float: the same grids read back with every value within half precision of the 32-bit file's
// (11 significant bits: relative error at most 2⁻¹¹, plus the smallest normal half where φ is near zero), in fewer
// bytes.
TEST(VdbFile, HalfFloatFilesHoldTheSameGridsToHalfPrecisionInFewerBytes) {
    Particles p = block(12, 10, 8);
    for (std::size_t i = 0; i < p.x.size(); ++i) p.v[i] = Vec3(Real(0.1) * Real(i % 7), Real(0.5), Real(-1));
    VdbSettings s;
    s.enabled = s.velocity = s.density = true;
    std::map<std::string, openvdb::GridBase::Ptr> grids[2];
    std::uintmax_t bytes[2];
    for (int half = 0; half < 2; ++half) {
        s.halfFloat = half == 1;
        const fs::path dir = freshDir(half ? "half_float" : "full_float");
        writeVdbFrame(p.view(true), s, FrameInfo{1, 0.0, "half", kRadius}, dir.string());
        bytes[half] = fs::file_size(dir / "fluid.0001.vdb");
        openvdb::io::File file((dir / "fluid.0001.vdb").string());
        file.open();
        for (auto& g : *file.getGrids()) grids[half][g->getName()] = g;
        file.close();
        fs::remove_all(dir);
    }
    // The values take half the bytes, the topology and headers the same: 0.88 of the file for this small block,
    // 0.59-0.64 for a 1M-particle frame (docs/outputs.md).
    EXPECT_LT(double(bytes[1]), 0.95 * double(bytes[0])) << bytes[1] << " against " << bytes[0] << " bytes";
    const double relative = std::ldexp(1.0, -11), smallest = 6.2e-5;  // 2⁻¹¹; the smallest normal half is 6.1e-5
    for (const char* name : {"surface", "density"}) {
        auto full = openvdb::gridPtrCast<openvdb::FloatGrid>(grids[0][name]);
        auto half = openvdb::gridPtrCast<openvdb::FloatGrid>(grids[1][name]);
        ASSERT_TRUE(full && half) << name;
        EXPECT_EQ(half->activeVoxelCount(), full->activeVoxelCount()) << name;
        auto acc = half->getConstAccessor();
        double worst = 0;
        for (auto v = full->cbeginValueOn(); v; ++v) {
            const double a = *v, b = acc.getValue(v.getCoord());
            worst = std::max(worst, std::abs(a - b) / (relative * std::abs(a) + smallest * half->voxelSize()[0]));
        }
        EXPECT_LE(worst, 1.0) << name;
    }
    auto fullVel = openvdb::gridPtrCast<openvdb::Vec3SGrid>(grids[0]["vel"]);
    auto halfVel = openvdb::gridPtrCast<openvdb::Vec3SGrid>(grids[1]["vel"]);
    ASSERT_TRUE(fullVel && halfVel);
    auto acc = halfVel->getConstAccessor();
    for (auto v = fullVel->cbeginValueOn(); v; ++v)
        for (int a = 0; a < 3; ++a)
            ASSERT_NEAR(acc.getValue(v.getCoord())[a], (*v)[a], relative * std::abs((*v)[a]) + 6.2e-5);
}

TEST(VdbFile, FramesAreNamedOneBasedWithFourDigits) {
    EXPECT_EQ(frameFileName("fluid", 1, "vdb"), "fluid.0001.vdb");
    EXPECT_EQ(frameFileName("fluid_mesh", 42, "ply"), "fluid_mesh.0042.ply");
}

TEST(VdbFile, WriteBelowARegularFileFailsWithoutLeavingAFile) {
    // A directory whose parent is a regular file cannot exist, even for root (chmod would not stop root).
    const fs::path dir = freshDir("blocked");
    std::ofstream(dir / "not_a_dir") << "x";
    const Particles p = block(3, 3, 3);
    VdbSettings s;
    s.enabled = true;
    EXPECT_THROW(writeVdbFrame(p.view(), s, FrameInfo{1, 0, "x", kRadius}, (dir / "not_a_dir" / "out").string()),
                 std::runtime_error);
    std::size_t files = 0;
    for (auto& e : fs::recursive_directory_iterator(dir)) files += e.is_regular_file();
    EXPECT_EQ(files, 1u);  // only the blocker
    fs::remove_all(dir);
}

TEST(VdbCli, AFailedFrameWriteStopsTheRunWithExitFourAndNoPartialFile) {
    // Frame 2's name is taken by a directory, so its rename fails mid-run (also for root); frame 1 stays whole.
    const fs::path dir = freshDir("cli");
    fs::create_directories(dir / "fluid.0002.vdb");
    const std::string cmd = std::string(SWIRL_BINARY) + " run " + test::sourcePath("assets/scenes/hydrostatic_2d.json") +
                            " --end-time 0.05 --quiet --set outputs.vdb={} --set simulation.fps=20 --out " + dir.string() +
                            " 2> " + (dir / "stderr.txt").string();
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 4);
    std::ifstream err(dir / "stderr.txt");
    const std::string message((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
    EXPECT_NE(message.find("fluid.0002.vdb"), std::string::npos) << message;
    EXPECT_FALSE(fs::exists(dir / "fluid.0002.vdb.tmp"));
    ASSERT_TRUE(fs::exists(dir / "fluid.0001.vdb"));
    openvdb::io::File f((dir / "fluid.0001.vdb").string());
    EXPECT_NO_THROW(f.open());
    fs::remove_all(dir);
}

TEST(VdbCli, AnOutputDirectoryBelowARegularFileFailsBeforeSimulating) {
    const fs::path dir = freshDir("cli_blocked");
    std::ofstream(dir / "file") << "x";
    const std::string cmd = std::string(SWIRL_BINARY) + " run " + test::sourcePath("assets/scenes/hydrostatic_2d.json") +
                            " --end-time 0.01 --quiet --set outputs.vdb={} --out " + (dir / "file" / "out").string() +
                            " 2> /dev/null";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    fs::remove_all(dir);
}

TEST(VdbSettings, RegistryDefaultsEqualTheSurfaceSettingsAPreviewUsesWithoutOutputsVdb) {
    Json scene = Json::parse(R"({
      "simulation": { "dimension": 2, "particle_radius": 0.01 },
      "fluid": { "blocks": [ { "min": [0, 0], "max": [0.1, 0.1] } ] },
      "outputs": { "vdb": {} }
    })");
    const VdbSettings s = vdbSettingsFrom(resolveScene(scene, "<test>")["outputs"]);
    const SurfaceSettings d;
    EXPECT_EQ(s.surface.method, d.method);
    EXPECT_EQ(s.surface.smoothingRadius, d.smoothingRadius);
    EXPECT_EQ(s.surface.voxelSize, d.voxelSize);
    EXPECT_EQ(s.surface.radiusScale, d.radiusScale);
    EXPECT_EQ(s.surface.smoothingIterations, d.smoothingIterations);
    EXPECT_EQ(s.surface.halfWidth, d.halfWidth);
}

TEST(VdbSettings, OmegaWithoutMicropolarIsASceneErrorNamingThePath) {
    // The exit status and the message are checked apart: a pipe into grep would report grep's status only.
    const fs::path dir = freshDir("omega_without_micropolar");
    const test::ProcessResult r =
        test::runSwirl({"run", test::sourcePath("assets/scenes/hydrostatic_2d.json"), "--end-time", "0", "--quiet",
                        "--set", "outputs.vdb.omega=true", "--out", (dir / "out").string()},
                       dir / "log.txt");
    EXPECT_EQ(r.exitCode, 2) << r.output;  // kExitBadInput: a scene error, nothing simulated
    EXPECT_NE(r.output.find("outputs.vdb.omega: "), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out" / "fluid.0001.vdb"));
    fs::remove_all(dir);
}

TEST(Preview, RendersTheSurfaceAndMeshesWhereTheCameraLooks) {
    // A sphere of radius 0.5 m at the origin and a red triangle to its right, seen from z = 3 m.
    auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(0.5f, openvdb::Vec3f(0, 0, 0), 0.02f);
    PreviewMesh tri;
    tri.triangles.push_back({Vec3d(0.8, -0.2, 0), Vec3d(1.2, -0.2, 0), Vec3d(1.0, 0.2, 0)});
    tri.colour = Vec3d(1, 0, 0);
    PreviewCamera cam;
    cam.position = Vec3d(0, 0, 3);
    const Image img = renderPreview(sphere.get(), {tri}, cam, 160, 90);
    const std::uint8_t* centre = img.pixel(80, 45);
    EXPECT_GT(centre[2], centre[0] + 40) << "the water is blue";
    const std::uint8_t* corner = img.pixel(2, 2);
    EXPECT_LT(std::abs(int(corner[0]) - int(corner[2])), 30) << "background is grey";
    // The triangle's centroid (1.0, -0.07, 0) projects right of centre: tan(22.5°) · 16/9 spans half the width at z = 0.
    const int tx = int(80 + 80 * (1.0 / 3.0) / (std::tan(22.5 * M_PI / 180) * 16.0 / 9.0));
    const int ty = int(45 + 45 * (0.067 / 3.0) / std::tan(22.5 * M_PI / 180));
    const std::uint8_t* red = img.pixel(tx, ty);
    EXPECT_GT(red[0], red[2] + 40) << "the mesh is drawn in its colour at " << tx << "," << ty;
    const std::string png = encodePng(img);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    const Image sheet = contactSheet({downscale(img, 40), downscale(img, 40), downscale(img, 40)}, 2);
    EXPECT_EQ(sheet.width, 2 * 40 + 3 * 4);
}

TEST(Preview, AMeshInItsTriangleTreeDrawsWhatItsTrianglesTestedOneByOneDraw) {
    // A bumpy sphere of 7,200 triangles with overlapping layers (two shells), the water sphere in front of part
    // of it: the tree (Bullet's BVH) must find, for every pixel, the nearest triangle a test of every triangle
    // finds. One mesh per triangle makes each tree hold one triangle, so every ray tests every triangle.
    PreviewMesh shells;
    shells.colour = Vec3d(0.9, 0.5, 0.1);
    const int nu = 60, nv = 30;
    for (double radius : {0.40, 0.43}) {
        auto at = [&](int i, int j) {
            const double u = 2 * M_PI * i / nu, v = M_PI * j / nv;
            const double r = radius * (1 + 0.08 * std::sin(5 * u) * std::sin(4 * v));
            return Vec3d(0.9 + r * std::sin(v) * std::cos(u), r * std::cos(v), r * std::sin(v) * std::sin(u));
        };
        for (int i = 0; i < nu; ++i)
            for (int j = 0; j < nv; ++j) {
                shells.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
                shells.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
            }
    }
    std::vector<PreviewMesh> oneByOne;
    for (const auto& t : shells.triangles) oneByOne.push_back(PreviewMesh{{t}, shells.colour});
    auto water = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(0.3f, openvdb::Vec3f(0.4f, 0, 0.4f), 0.02f);
    PreviewCamera cam;
    cam.position = Vec3d(0.3, 0.4, 2.5);
    cam.lookAt = Vec3d(0.7, 0, 0);
    const Image tree = renderPreview(water.get(), {shells}, cam, 96, 54);
    const Image each = renderPreview(water.get(), oneByOne, cam, 96, 54);
    ASSERT_EQ(tree.rgb.size(), each.rgb.size());
    std::size_t differ = 0, meshPixels = 0;
    for (std::size_t k = 0; k < tree.rgb.size(); k += 3) {
        differ += !std::equal(&tree.rgb[k], &tree.rgb[k] + 3, &each.rgb[k]);
        meshPixels += tree.rgb[k] > tree.rgb[k + 2] + 20;  // orange: the shells
    }
    EXPECT_EQ(differ, 0u);
    EXPECT_GT(meshPixels, 300u) << "the shells are in the picture";

    // Trees kept between frames: the same mesh again reuses its tree, a moved one gets a new tree.
    PreviewMeshTrees kept;
    EXPECT_EQ(renderPreview(water.get(), {shells}, cam, 96, 54, &kept).rgb, tree.rgb);
    EXPECT_EQ(renderPreview(water.get(), {shells}, cam, 96, 54, &kept).rgb, tree.rgb);
    PreviewMesh moved = shells;
    for (auto& t : moved.triangles)
        for (Vec3d& v : t) v += Vec3d(-0.3, 0.1, 0);
    EXPECT_EQ(renderPreview(water.get(), {moved}, cam, 96, 54, &kept).rgb, renderPreview(water.get(), {moved}, cam, 96, 54).rgb);
    EXPECT_NE(renderPreview(water.get(), {moved}, cam, 96, 54, &kept).rgb, tree.rgb);
}

TEST(VdbSurface, TheFieldSurfaceIsTheSameBitForBitOnOneAndTwoThreads) {
    // The default surface's stages run over leaves and cells in parallel (cell index, band mask, φ, redistancing,
    // pieces and their volume offsets); each sums in a fixed order, so the thread count must not show in a bit.
    // A block with a splash above it: one piece with a free surface, drops and their narrow bands.
    Particles p = block(12, 8, 12);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-0.06, 0.06);
    for (int i = 0; i < 600; ++i) p.add(Vec3d(0.13 + u(rng), 0.12 + u(rng), 0.13 + u(rng)));
    VdbSettings s;
    ASSERT_EQ(s.surface.method, "zhu_bridson");
    auto surfaceOn = [&](int threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
        return buildSurface(p.view(), s.surface);
    };
    const openvdb::FloatGrid::Ptr one = surfaceOn(1), two = surfaceOn(2);
    ASSERT_GT(one->activeVoxelCount(), 10000u);
    EXPECT_EQ(one->activeVoxelCount(), two->activeVoxelCount());
    EXPECT_EQ(differingVoxels(*one, *two), 0u) << "active voxels whose value or state differs between one and two threads";
}

TEST(VdbFile, TheSameStateGivesTheSameBytesApartFromTheFileUuid) {
    // Reproducible output: the rasterisation's union (min), the per-leaf gather in sorted particle order and the
    // point partitioning do not depend on thread scheduling.
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    Particles p;
    for (int i = 0; i < 2000; ++i) p.add(Vec3d(u(rng), u(rng), u(rng)), Vec3d(u(rng), u(rng), u(rng)));
    VdbSettings s;
    s.enabled = s.velocity = s.omega = s.density = s.points = true;
    auto encode = [&] {
        const ParticleView v = p.view(true);
        const FieldGrids f = buildFieldGrids(v, 2 * kRadius, true, true, true);
        return encodeVdb({buildSurface(v, s.surface), f.velocity, f.omega, f.density, buildPointsGrid(v)},
                         FrameInfo{1, 0, "repro", kRadius});
    };
    const std::string a = encode(), b = encode();
    EXPECT_EQ(a.size(), b.size());
    // Except the file's UUID: OpenVDB writes a random one, 36 characters after the 21-byte header start.
    std::vector<std::size_t> diff;
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
        if (a[i] != b[i] && (i < 21 || i >= 57)) diff.push_back(i);
    std::string where;
    for (std::size_t k = 0; k < std::min<std::size_t>(diff.size(), 50); ++k) where += std::to_string(diff[k]) + " ";
    EXPECT_TRUE(diff.empty()) << diff.size() << " bytes differ of " << a.size() << ": " << where;
}

TEST(VdbFile, AnExportReportsItsStagesInPipelineOrderAndTheSameSurface) {
    // bench_vdb_export --stages reads these (docs/performance.md's splits): every stage of the default surface and
    // the file's encoding, once each in a frame without tanks, in the order they run; timing them changes nothing.
    Particles p = block(10, 6, 10);
    for (int i = 0; i < 40; ++i) p.add(Vec3d(0.05 + 0.004 * i, 0.2, 0.1));  // a jet of drops above the block
    VdbSettings s;
    s.enabled = true;
    const fs::path dir = freshDir("stages");
    StageTimer timer;
    const openvdb::FloatGrid::Ptr timed = writeVdbFrame(p.view(), s, FrameInfo{1, 0, "stages", kRadius}, dir.string(), &timer);
    std::vector<std::string> names;
    for (const StageTimer::Stage& stage : timer.stages()) {
        names.push_back(stage.name);
        EXPECT_EQ(stage.calls, 1) << stage.name;
        EXPECT_GE(stage.seconds, 0.0) << stage.name;
    }
    const std::vector<std::string> expected = {"cell index", "band mask", "phi", "freeing the cell index and mask",
                                               "redistancing", "clip and trim", "pieces: labels",
                                               "pieces: particles' volumes", "pieces: measures", "pieces: shifts",
                                               "final trim", "encoding and writing"};
    EXPECT_EQ(names, expected);
    const openvdb::FloatGrid::Ptr plain = buildSurface(p.view(), s.surface);
    ASSERT_EQ(timed->activeVoxelCount(), plain->activeVoxelCount());
    EXPECT_EQ(differingVoxels(*timed, *plain), 0u);
    fs::remove_all(dir);
}

namespace {

// The bytes OpenVDB's writer gives for `grids` (UUID bytes blanked: a random one per archive).
std::string archiveBytes(const openvdb::GridPtrVec& grids, std::uint32_t compression) {
    std::ostringstream os(std::ios_base::binary);
    openvdb::io::Stream stream(os);
    stream.setCompression(compression);
    stream.write(grids);
    std::string bytes = std::move(os).str();
    for (std::size_t i = 21; i < std::min<std::size_t>(57, bytes.size()); ++i) bytes[i] = 0;
    return bytes;
}

}  // namespace

TEST(VdbFile, ParallelEncodingWritesOpenVdbsOwnBytes) {
    // A sphere of radius 80 voxels (~2,600 leaves, both inactive values ±background in its leaves) and a vector
    // grid with a mix of active and inactive voxels; encoded as the exporter does (runs of 256 leaves, 32 runs a
    // batch) and in runs of 16, 4 a batch (40 batches and a partial one: the batching's seams).
    auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(80.f, openvdb::Vec3f(0.5f, 0.25f, 0.f), 1.f);
    sphere->setName("surface");
    ASSERT_GT(sphere->tree().leafCount(), 40u * 16 * 4);
    auto vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.f));
    vel->setName("vel");
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> c(-40, 40);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    auto acc = vel->getAccessor();
    for (int i = 0; i < 20000; ++i) acc.setValue(openvdb::Coord(c(rng), c(rng), c(rng)), openvdb::Vec3s(u(rng), u(rng), u(rng)));
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
    namespace io = openvdb::io;
    for (const std::uint32_t compression : {std::uint32_t(io::COMPRESS_NONE), std::uint32_t(io::COMPRESS_ACTIVE_MASK),
                                            std::uint32_t(io::COMPRESS_ACTIVE_MASK | io::COMPRESS_BLOSC)})
        for (const bool half : {false, true}) {
            sphere->setSaveFloatAsHalf(half), vel->setSaveFloatAsHalf(half);
            const std::string own = archiveBytes({sphere, vel}, compression);
            const std::string exporter = archiveBytes({withParallelEncoding(sphere), withParallelEncoding(vel)}, compression);
            const std::string small = archiveBytes({std::make_shared<ParallelEncodedGrid<openvdb::FloatGrid, 16, 4>>(*sphere),
                                                    std::make_shared<ParallelEncodedGrid<openvdb::Vec3SGrid, 16, 4>>(*vel)},
                                                   compression);
            EXPECT_GT(own.size(), 100000u);
            const std::string what = "compression " + std::to_string(compression) + (half ? ", half floats" : "");
            EXPECT_TRUE(own == exporter) << what << ": " << own.size() << " against " << exporter.size() << " bytes";
            EXPECT_TRUE(own == small) << what << ": " << own.size() << " against " << small.size() << " bytes";
        }
}

namespace {

// The codec named in a file's `file_compression` metadata for its first grid, and whether every grid read back has
// the values and active voxels of the one written.
std::string codecOfAndSameGrids(const std::string& bytes, const openvdb::GridPtrVec& written, bool& same) {
    std::istringstream in(bytes, std::ios_base::binary);
    openvdb::io::Stream stream(in);
    const openvdb::GridPtrVecPtr read = stream.getGrids();
    same = read && read->size() == written.size();
    for (std::size_t g = 0; same && g < written.size(); ++g) {
        auto a = openvdb::GridBase::grid<openvdb::FloatGrid>(written[g]), b = openvdb::GridBase::grid<openvdb::FloatGrid>((*read)[g]);
        same = a && b && a->tree().hasSameTopology(b->tree());
        for (auto v = a->cbeginValueAll(); same && v; ++v) same = b->tree().getValue(v.getCoord()) == *v;
    }
    return read && !read->empty() ? (*read)[0]->metaValue<std::string>("file_compression") : "";
}

}  // namespace

TEST(VdbFile, AutoCompressionUsesBloscWhereItSavesATenthAndLosesNothingWithout) {
    // A level-set box (its flat faces repeat the band's values, as calm water's do: Blosc halves them) and a band of
    // white noise (nothing to compress, as in a splash's band), each written with "auto", "blosc" and "none".
    auto box = openvdb::tools::createLevelSetBox<openvdb::FloatGrid>(
        openvdb::math::BBox<openvdb::Vec3s>(openvdb::Vec3s(-40.5f), openvdb::Vec3s(40.5f)), *openvdb::math::Transform::createLinearTransform(1.0));
    box->setName("surface");
    auto noise = box->deepCopy();
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(-3.f, 3.f);
    for (auto v = noise->beginValueOn(); v; ++v) v.setValue(u(rng));
    const FrameInfo info{1, 0, "codec", kRadius};
    for (const auto& [grid, autoCodec] : {std::make_pair(box, std::string("blosc + active values")),
                                          std::make_pair(noise, std::string("active values"))}) {
        const openvdb::GridPtrVec grids{grid};
        bool same = false;
        const std::string automatic = encodeVdb(grids, info, "auto"), blosc = encodeVdb(grids, info, "blosc"),
                          none = encodeVdb(grids, info, "none");
        EXPECT_EQ(codecOfAndSameGrids(automatic, grids, same), autoCodec);
        EXPECT_TRUE(same);
        EXPECT_EQ(codecOfAndSameGrids(blosc, grids, same), "blosc + active values");
        EXPECT_TRUE(same);
        EXPECT_EQ(codecOfAndSameGrids(none, grids, same), "active values");
        EXPECT_TRUE(same);
        EXPECT_EQ(automatic.size(), autoCodec == "active values" ? none.size() : blosc.size());
        if (grid == box) EXPECT_LT(double(blosc.size()), 0.9 * double(none.size()));
        else EXPECT_GT(double(blosc.size()), 0.9 * double(none.size()));
    }
}
