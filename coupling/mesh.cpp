#include "coupling/mesh.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sys/stat.h>

namespace swirl {

Aabb TriangleMesh::bounds() const {
    Aabb b{Vec3d::Constant(1e300), Vec3d::Constant(-1e300)};
    for (const Vec3d& v : vertices) b.extend(Aabb{v, v});
    return b;
}

void TriangleMesh::transform(double scale, const Eigen::Matrix3d& rotation, const Vec3d& translation) {
    for (Vec3d& v : vertices) v = rotation * (scale * v) + translation;
}

TriangleMesh loadMesh(const std::string& path) {
    struct stat st {};
    if (stat(path.c_str(), &st) != 0) throw MeshError(path + ": mesh file not found");
    Assimp::Importer importer;
    // Positions only: no normals or UVs are needed, and joining identical vertices gives the shared
    // edges that the closedness check and the sampling's vertex offsets rely on.
    importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                                            aiComponent_COLORS | aiComponent_TEXCOORDS);
    const aiScene* scene = importer.ReadFile(
        path, aiProcess_Triangulate | aiProcess_RemoveComponent | aiProcess_JoinIdenticalVertices |
                  aiProcess_PreTransformVertices | aiProcess_FindDegenerates | aiProcess_SortByPType);
    if (!scene) throw MeshError(path + ": cannot read the mesh: " + importer.GetErrorString());
    TriangleMesh m;
    for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
        const aiMesh* am = scene->mMeshes[mi];
        const int base = int(m.vertices.size());
        for (unsigned v = 0; v < am->mNumVertices; ++v)
            m.vertices.emplace_back(am->mVertices[v].x, am->mVertices[v].y, am->mVertices[v].z);
        for (unsigned f = 0; f < am->mNumFaces; ++f) {
            const aiFace& face = am->mFaces[f];
            if (face.mNumIndices != 3) continue;  // points and lines
            m.triangles.push_back({base + int(face.mIndices[0]), base + int(face.mIndices[1]), base + int(face.mIndices[2])});
        }
    }
    if (m.triangles.empty()) throw MeshError(path + ": the mesh has no triangles");
    // Separate meshes of one file share vertices by position only: weld them (exact positions).
    std::map<std::array<double, 3>, int> welded;
    std::vector<int> remap(m.vertices.size());
    std::vector<Vec3d> unique;
    for (std::size_t v = 0; v < m.vertices.size(); ++v) {
        const std::array<double, 3> key{m.vertices[v].x(), m.vertices[v].y(), m.vertices[v].z()};
        auto [it, inserted] = welded.emplace(key, int(unique.size()));
        if (inserted) unique.push_back(m.vertices[v]);
        remap[v] = it->second;
    }
    m.vertices = std::move(unique);
    for (auto& t : m.triangles)
        for (int& i : t) i = remap[i];
    return m;
}

void writeObj(const TriangleMesh& mesh, const std::string& path, const std::string& comment) {
    std::ofstream out(path);
    if (!out) throw MeshError(path + ": cannot write the mesh");
    if (!comment.empty()) out << "# " << comment << "\n";
    out.precision(9);
    for (const Vec3d& v : mesh.vertices) out << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
    for (const auto& t : mesh.triangles) out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
    if (!out) throw MeshError(path + ": write failed");
}

TriangleMesh makeBoxMesh(const Vec3d& h) {
    TriangleMesh m;
    for (int i = 0; i < 8; ++i)
        m.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
    // Two triangles per face, counter-clockwise from outside.
    const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
    for (const auto& q : quads) {
        m.triangles.push_back({q[0], q[1], q[2]});
        m.triangles.push_back({q[0], q[2], q[3]});
    }
    return m;
}

TriangleMesh makeSphereMesh(double radius, int subdivisions) {
    // Icosphere: an icosahedron whose faces are split in four `subdivisions` times, projected on the sphere.
    const double t = (1 + std::sqrt(5.0)) / 2;
    TriangleMesh m;
    m.vertices = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                  {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (auto& v : m.vertices) v.normalize();
    for (int s = 0; s < subdivisions; ++s) {
        std::map<std::pair<int, int>, int> mid;
        auto midpoint = [&](int a, int b) {
            const auto key = std::minmax(a, b);
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
            return mid[key] = int(m.vertices.size()) - 1;
        };
        std::vector<std::array<int, 3>> next;
        for (const auto& f : m.triangles) {
            const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
            next.push_back({f[0], a, c});
            next.push_back({f[1], b, a});
            next.push_back({f[2], c, b});
            next.push_back({a, b, c});
        }
        m.triangles = std::move(next);
    }
    for (auto& v : m.vertices) v *= radius;
    return m;
}

TriangleMesh makeCylinderMesh(double radius, double halfHeight, int segments) {
    TriangleMesh m;
    for (int k = 0; k < segments; ++k) {
        const double a = 2 * M_PI * k / segments;
        m.vertices.emplace_back(radius * std::cos(a), -halfHeight, -radius * std::sin(a));
        m.vertices.emplace_back(radius * std::cos(a), halfHeight, -radius * std::sin(a));
    }
    const int bottom = int(m.vertices.size()), top = bottom + 1;
    m.vertices.emplace_back(0, -halfHeight, 0);
    m.vertices.emplace_back(0, halfHeight, 0);
    for (int k = 0; k < segments; ++k) {
        const int b0 = 2 * k, t0 = b0 + 1, b1 = 2 * ((k + 1) % segments), t1 = b1 + 1;
        m.triangles.push_back({b0, b1, t1});
        m.triangles.push_back({b0, t1, t0});
        m.triangles.push_back({bottom, b1, b0});
        m.triangles.push_back({top, t0, t1});
    }
    return m;
}

TriangleMesh makePropellerMesh(const PropellerSettings& p) {
    TriangleMesh m = makeCylinderMesh(p.hubRadius, 0.5 * p.hubLength, 32);
    const double tipRadius = 0.5 * p.diameter;
    for (int k = 0; k < p.blades; ++k) {
        const double phi = 2 * M_PI * k / p.blades;
        const int base = int(m.vertices.size());
        for (int s = 0; s <= p.stations; ++s) {
            // The root sits slightly inside the hub so that hub and blade overlap instead of leaving a slit.
            const double rho = p.hubRadius * 0.95 + (tipRadius - 0.95 * p.hubRadius) * s / p.stations;
            const double theta = std::atan2(p.pitch, 2 * M_PI * rho);
            const Vec3d radial(std::cos(phi), 0, -std::sin(phi));
            const Vec3d tangent = Vec3d::UnitY().cross(radial);  // direction of motion turning about +y
            const Vec3d chordDir = std::cos(theta) * tangent + std::sin(theta) * Vec3d::UnitY();
            const Vec3d thickDir = -std::sin(theta) * tangent + std::cos(theta) * Vec3d::UnitY();
            const Vec3d c = rho * radial;
            const double hc = 0.5 * p.chord, ht = 0.5 * p.thickness;
            m.vertices.push_back(c - hc * chordDir - ht * thickDir);
            m.vertices.push_back(c + hc * chordDir - ht * thickDir);
            m.vertices.push_back(c + hc * chordDir + ht * thickDir);
            m.vertices.push_back(c - hc * chordDir + ht * thickDir);
        }
        std::vector<std::array<int, 3>> tris;
        for (int s = 0; s < p.stations; ++s)
            for (int e = 0; e < 4; ++e) {
                const int a = base + 4 * s + e, b = base + 4 * s + (e + 1) % 4;
                const int c = b + 4, d = a + 4;
                tris.push_back({a, b, c});
                tris.push_back({a, c, d});
            }
        const int root = base, tip = base + 4 * p.stations;
        tris.push_back({root, root + 2, root + 1});
        tris.push_back({root, root + 3, root + 2});
        tris.push_back({tip, tip + 1, tip + 2});
        tris.push_back({tip, tip + 2, tip + 3});
        // Orient outwards: the blade's signed volume must be positive.
        TriangleMesh blade;
        blade.vertices = m.vertices;
        blade.triangles = tris;
        if (computeMassProperties(blade).volume < 0)
            for (auto& t : tris) std::swap(t[1], t[2]);
        m.triangles.insert(m.triangles.end(), tris.begin(), tris.end());
    }
    return m;
}

std::string closednessProblem(const TriangleMesh& mesh) {
    // Directed edge counts: in a closed, consistently oriented mesh each directed edge appears once and
    // its reverse once.
    std::map<std::pair<int, int>, int> directed;
    for (const auto& t : mesh.triangles)
        for (int e = 0; e < 3; ++e) ++directed[{t[e], t[(e + 1) % 3]}];
    std::size_t open = 0, nonManifold = 0, flipped = 0;
    for (const auto& [edge, count] : directed) {
        if (count > 1) ++nonManifold;
        auto rev = directed.find({edge.second, edge.first});
        if (rev == directed.end()) ++open;
        else if (rev->second != count) ++flipped;
    }
    if (open) return std::to_string(open) + " edges belong to one triangle only (the mesh has holes)";
    if (nonManifold) return std::to_string(nonManifold) + " edges are traversed twice in the same direction (inconsistent orientation or non-manifold)";
    if (flipped) return std::to_string(flipped) + " edges are shared by more than two triangles";
    return "";
}

MassProperties computeMassProperties(const TriangleMesh& mesh) {
    // Each triangle (a, b, c) spans a signed tetrahedron with the origin. With A = [a b c], its volume is
    // det(A)/6 and its second moment ∫ x xᵀ dV = det(A) A C Aᵀ with the canonical C = (1 + δ_ij)/120.
    Eigen::Matrix3d canonical;
    canonical << 2, 1, 1, 1, 2, 1, 1, 1, 2;
    canonical /= 120.0;
    // Relative to a point near the mesh for round-off.
    const Aabb b = mesh.bounds();
    const Vec3d o = 0.5 * (b.min + b.max);
    double volume = 0;
    Vec3d first = Vec3d::Zero();
    Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
    for (const auto& t : mesh.triangles) {
        Eigen::Matrix3d A;
        A.col(0) = mesh.vertices[t[0]] - o;
        A.col(1) = mesh.vertices[t[1]] - o;
        A.col(2) = mesh.vertices[t[2]] - o;
        const double det = A.determinant();
        volume += det / 6;
        first += det / 24 * (A.col(0) + A.col(1) + A.col(2));
        second += det * A * canonical * A.transpose();
    }
    MassProperties p;
    p.volume = volume;
    if (volume == 0) return p;
    const Vec3d c = first / volume;
    p.centreOfMass = c + o;
    const Eigen::Matrix3d covariance = second - volume * c * c.transpose();  // about the centre of mass
    p.inertiaPerDensity = covariance.trace() * Eigen::Matrix3d::Identity() - covariance;
    return p;
}

Eigen::Matrix3d rotationFromEulerDegrees(const Vec3d& d) {
    const double k = M_PI / 180;
    return (Eigen::AngleAxisd(d.z() * k, Vec3d::UnitZ()) * Eigen::AngleAxisd(d.y() * k, Vec3d::UnitY()) *
            Eigen::AngleAxisd(d.x() * k, Vec3d::UnitX()))
        .toRotationMatrix();
}

}  // namespace swirl
