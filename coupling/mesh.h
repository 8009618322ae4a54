// Triangle meshes for rigid bodies: loading through assimp, built-in primitives, closedness and the mass
// properties of the enclosed solid.
#pragma once

#include "fluid/types.h"

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

namespace swirl {

// A mesh or body that cannot be used: names the file (or body) and what is wrong with it.
class MeshError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct TriangleMesh {
    std::vector<Vec3d> vertices;               // m
    std::vector<std::array<int, 3>> triangles;  // counter-clockwise seen from outside

    Aabb bounds() const;
    // Applies x ↦ R (s x) + t.
    void transform(double scale, const Eigen::Matrix3d& rotation, const Vec3d& translation);
};

// Any format assimp reads (OBJ, STL, PLY, FBX, glTF, ...): all meshes of the file merged, triangulated,
// identical vertices joined. Throws MeshError for a missing/unreadable file or a file with no triangles.
TriangleMesh loadMesh(const std::string& path);

// Writes an ASCII OBJ (used for the generated assets and the per-frame transformed meshes).
void writeObj(const TriangleMesh& mesh, const std::string& path, const std::string& comment = "");

TriangleMesh makeBoxMesh(const Vec3d& halfExtents);
TriangleMesh makeSphereMesh(double radius, int subdivisions = 3);
// Axis along y.
TriangleMesh makeCylinderMesh(double radius, double halfHeight, int segments = 48);

// A propeller about the y axis, hub centred at the origin: `blades` twisted blades of rectangular
// section from the hub to radius diameter/2, with the pitch angle θ(ρ) = atan(P / 2πρ) of a screw of
// pitch P (m per turn). Turning right-handed about +y, it screws towards +y and pushes water to −y.
// Every part (hub, each blade) is closed; blades start at the hub surface.
struct PropellerSettings {
    int blades = 3;
    double diameter = 0.3;     // m
    double pitch = 0.2;        // m per turn
    double hubRadius = 0.04;   // m
    double hubLength = 0.06;   // m, along y
    double chord = 0.08;       // m, blade width
    double thickness = 0.025;  // m, blade thickness
    int stations = 12;         // radial subdivisions of each blade
};
TriangleMesh makePropellerMesh(const PropellerSettings& p);

// Closed = every edge is shared by exactly two triangles that traverse it in opposite directions.
// Returns "" when closed, else why not ("12 boundary edges", ...).
std::string closednessProblem(const TriangleMesh& mesh);

// Volume (m³), centre of mass (m) and inertia tensor about the centre of mass for unit density (m⁵),
// from the signed tetrahedra of a closed mesh (divergence theorem). Inward-facing meshes give a negative
// volume, which callers treat as an error.
struct MassProperties {
    double volume = 0;
    Vec3d centreOfMass{0, 0, 0};
    Eigen::Matrix3d inertiaPerDensity = Eigen::Matrix3d::Zero();
};
MassProperties computeMassProperties(const TriangleMesh& mesh);

// Rotation from Euler angles in degrees: R = Rz(z) Ry(y) Rx(x) (x first).
Eigen::Matrix3d rotationFromEulerDegrees(const Vec3d& degrees);

}  // namespace swirl
