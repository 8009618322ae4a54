// Meshes and surface samples for rigid bodies: exact mass properties, closedness, assimp round trip,
// and samples that cover the surface at the requested spacing and depth.
#include "coupling/mesh.h"
#include "coupling/surface_sampling.h"

#include <Eigen/Eigenvalues>
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

using namespace swirl;

TEST(Mesh, BoxMassPropertiesAreExact) {
    const Vec3d h(0.3, 0.2, 0.1);
    TriangleMesh m = makeBoxMesh(h);
    m.transform(1.0, rotationFromEulerDegrees(Vec3d(10, 20, 30)), Vec3d(1, 2, 3));
    const MassProperties p = computeMassProperties(m);
    EXPECT_NEAR(p.volume, 8 * h.prod(), 1e-12);
    EXPECT_NEAR((p.centreOfMass - Vec3d(1, 2, 3)).norm(), 0, 1e-12);
    // Principal moments per unit density: V (b² + c²) / 3 with half extents.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> e(p.inertiaPerDensity);
    const double V = p.volume;
    Eigen::Vector3d expected(V * (0.2 * 0.2 + 0.1 * 0.1) / 3, V * (0.3 * 0.3 + 0.1 * 0.1) / 3, V * (0.3 * 0.3 + 0.2 * 0.2) / 3);
    std::sort(expected.data(), expected.data() + 3);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(e.eigenvalues()[k], expected[k], 1e-12);
    EXPECT_EQ(closednessProblem(m), "");
}

TEST(Mesh, SphereAndCylinderApproachTheirVolumes) {
    // An icosphere with 3 subdivisions (1280 faces) lies inside the sphere: volume 0.5 % low; a
    // 48-segment prism is 0.29 % below the cylinder (sin(2π/n) n / 2π).
    const MassProperties s = computeMassProperties(makeSphereMesh(0.5, 3));
    EXPECT_NEAR(s.volume / (4.0 / 3 * M_PI * 0.125), 1.0, 0.01);
    EXPECT_LT(s.volume, 4.0 / 3 * M_PI * 0.125);
    const MassProperties c = computeMassProperties(makeCylinderMesh(0.2, 0.5, 48));
    EXPECT_NEAR(c.volume / (M_PI * 0.04 * 1.0), std::sin(2 * M_PI / 48) * 48 / (2 * M_PI), 1e-9);
    EXPECT_EQ(closednessProblem(makeSphereMesh(1, 2)), "");
    EXPECT_EQ(closednessProblem(makeCylinderMesh(1, 1, 12)), "");
}

TEST(Mesh, OpenMeshIsReported) {
    TriangleMesh m = makeBoxMesh(Vec3d(1, 1, 1));
    m.triangles.pop_back();
    EXPECT_NE(closednessProblem(m).find("holes"), std::string::npos);
}

TEST(Mesh, ObjRoundTripThroughAssimpKeepsTheSolid) {
    const std::string path = test::scratchPath("mesh_test.obj").string();
    const TriangleMesh box = makeCylinderMesh(0.1, 0.2, 16);
    writeObj(box, path);
    const TriangleMesh back = loadMesh(path);
    std::remove(path.c_str());
    EXPECT_EQ(back.triangles.size(), box.triangles.size());
    EXPECT_EQ(closednessProblem(back), "");
    EXPECT_NEAR(computeMassProperties(back).volume, computeMassProperties(box).volume, 1e-9);
}

TEST(Mesh, MissingFileNamesThePath) {
    try {
        loadMesh("/nonexistent/dragon.ply");
        FAIL();
    } catch (const MeshError& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/dragon.ply: mesh file not found"), std::string::npos);
    }
}

// Samples of a mesh lie `inset` inside the surface and leave no hole wider than the spacing: every point
// of the inset surface is within 0.75 d of a sample (a hexagonal lattice of spacing d has its deepest
// holes at d/√3 = 0.58 d; edges and the cleared margins add a little).
TEST(SurfaceSampling, SamplesCoverTheInsetSurfaceAtTheirSpacing) {
    const double d = 0.02, inset = 0.012;
    const TriangleMesh cyl = makeCylinderMesh(0.2, 0.15, 64);
    const std::vector<Vec3d> samples = sampleMeshSurface(cyl, d, inset);
    // Depth: on the side, radius 0.2 − inset; on the caps, |y| = 0.15 − inset.
    for (const Vec3d& p : samples) {
        const double radial = std::hypot(p.x(), p.z());
        const double fromSide = 0.2 - radial, fromCap = 0.15 - std::abs(p.y());
        EXPECT_NEAR(std::min(fromSide, fromCap), inset, 0.1 * inset) << p.transpose();
    }
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    double worst = 0;
    for (int k = 0; k < 2000; ++k) {
        const double a = 2 * M_PI * u(rng), y = (0.15 - inset) * (2 * u(rng) - 1);
        const double R = 0.2 - inset;
        const Vec3d q(R * std::cos(a), y, R * std::sin(a));
        double best = 1e9;
        for (const Vec3d& p : samples) best = std::min(best, (p - q).norm());
        worst = std::max(worst, best);
    }
    EXPECT_LT(worst, 0.75 * d) << "samples " << samples.size();
    // And not wastefully dense: within 40 % of one sample per d² of inset area (hexagonal: 1.15 per d²).
    const double area = 2 * M_PI * (0.2 - inset) * 2 * (0.15 - inset) + 2 * M_PI * std::pow(0.2 - inset, 2);
    EXPECT_LT(double(samples.size()), 1.4 * 1.155 * area / (d * d));
}

TEST(SurfaceSampling, InsetBoxCornersStayInsideEveryFace) {
    const TriangleMesh inset = insetMesh(makeBoxMesh(Vec3d(0.5, 0.3, 0.2)), 0.05);
    for (const Vec3d& v : inset.vertices) {
        EXPECT_NEAR(std::abs(v.x()), 0.45, 1e-9);
        EXPECT_NEAR(std::abs(v.y()), 0.25, 1e-9);
        EXPECT_NEAR(std::abs(v.z()), 0.15, 1e-9);
    }
}
