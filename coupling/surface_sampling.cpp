#include "coupling/surface_sampling.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

namespace swirl {

namespace {

long long packCell(long long x, long long y, long long z) {
    return (x & 0x1fffff) | ((y & 0x1fffff) << 21) | ((z & 0x1fffff) << 42);
}

}  // namespace

void PointHash::insert(const Vec3d& p) {
    const long long key = packCell((long long)std::floor(p.x() / cell_), (long long)std::floor(p.y() / cell_),
                                   (long long)std::floor(p.z() / cell_));
    cells_[key].push_back(int(points_.size()));
    points_.push_back(p);
}

bool PointHash::anyWithin(const Vec3d& p, double radius) const {
    const long long reach = (long long)std::ceil(radius / cell_);
    const long long cx = (long long)std::floor(p.x() / cell_), cy = (long long)std::floor(p.y() / cell_),
                    cz = (long long)std::floor(p.z() / cell_);
    const double r2 = radius * radius;
    for (long long dx = -reach; dx <= reach; ++dx)
        for (long long dy = -reach; dy <= reach; ++dy)
            for (long long dz = -reach; dz <= reach; ++dz) {
                auto it = cells_.find(packCell(cx + dx, cy + dy, cz + dz));
                if (it == cells_.end()) continue;
                for (int k : it->second)
                    if ((points_[k] - p).squaredNorm() < r2) return true;
            }
    return false;
}

TriangleMesh insetMesh(const TriangleMesh& mesh, double inset) {
    if (inset == 0) return mesh;
    // Unit normals of the faces around each vertex.
    std::vector<std::vector<Vec3d>> normals(mesh.vertices.size());
    for (const auto& t : mesh.triangles) {
        const Vec3d n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
        const double len = n.norm();
        if (len <= 0) continue;
        for (int k = 0; k < 3; ++k) normals[t[k]].push_back(n / len);
    }
    TriangleMesh out = mesh;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
        const auto& ns = normals[v];
        if (ns.empty()) continue;
        // Offset o with o·n_f = −inset for every face f around v (minimum-norm least squares: on a flat
        // or smooth patch it is −inset n, at an edge it goes along the bisector, at a corner it is exact).
        Eigen::MatrixXd A(ns.size(), 3);
        for (std::size_t f = 0; f < ns.size(); ++f) A.row(Eigen::Index(f)) = ns[f].transpose();
        const Eigen::VectorXd rhs = Eigen::VectorXd::Constant(Eigen::Index(ns.size()), -inset);
        Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
        svd.setThreshold(0.05);  // nearly parallel faces: treat as one plane instead of a huge offset
        Vec3d o = svd.solve(rhs);
        // Sharp spikes would send the vertex far inside; three insets is the most a cube corner needs (√3).
        if (o.norm() > 3 * inset) o *= 3 * inset / o.norm();
        out.vertices[v] += o;
    }
    return out;
}

namespace {

// Candidates on vertices, edges (spacing ≤ d) and face interiors (hexagonal lattice of spacing d, d/2
// clear of the edges), in that order.
std::vector<Vec3d> meshCandidates(const TriangleMesh& mesh, double d) {
    std::vector<Vec3d> out;
    std::vector<char> used(mesh.vertices.size(), 0);
    for (const auto& t : mesh.triangles)
        for (int k : t) used[k] = 1;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
        if (used[v]) out.push_back(mesh.vertices[v]);
    // Each edge once.
    std::map<std::pair<int, int>, char> edges;
    for (const auto& t : mesh.triangles)
        for (int e = 0; e < 3; ++e) edges[std::minmax(t[e], t[(e + 1) % 3])] = 1;
    for (const auto& [e, unused] : edges) {
        const Vec3d a = mesh.vertices[e.first], b = mesh.vertices[e.second];
        const int n = int(std::ceil((b - a).norm() / d - 1e-9));
        for (int k = 1; k < n; ++k) out.push_back(a + (b - a) * (double(k) / n));
    }
    // Face interiors: hexagonal lattice in the triangle's plane, aligned with its longest edge.
    const double rowStep = d * std::sqrt(3.0) / 2, margin = 0.5 * d;
    for (const auto& t : mesh.triangles) {
        Vec3d p[3] = {mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]};
        int longest = 0;
        for (int e = 1; e < 3; ++e)
            if ((p[(e + 1) % 3] - p[e]).squaredNorm() > (p[(longest + 1) % 3] - p[longest]).squaredNorm()) longest = e;
        const Vec3d A = p[longest], B = p[(longest + 1) % 3], C = p[(longest + 2) % 3];
        const double L = (B - A).norm();
        if (L < d) continue;  // the edge and vertex samples cover it
        const Vec3d e1 = (B - A) / L;
        Vec3d e2 = (C - A) - (C - A).dot(e1) * e1;
        const double cy = e2.norm();
        if (cy < d) continue;
        e2 /= cy;
        const double cx = (C - A).dot(e1);
        // Inward distance of (x, y) from the edges AB (y = 0), BC and CA.
        const Eigen::Vector2d a2(0, 0), b2(L, 0), c2(cx, cy);
        auto distance = [](const Eigen::Vector2d& q, const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
            const Eigen::Vector2d e = (to - from).normalized();
            return e.x() * (q.y() - from.y()) - e.y() * (q.x() - from.x());  // > 0 left of from→to
        };
        for (int j = 1; j * rowStep < cy; ++j) {
            const double y = j * rowStep;
            for (int i = 0; i * d < L; ++i) {
                const Eigen::Vector2d q((i + 0.5 * (j & 1)) * d, y);
                if (distance(q, b2, c2) < margin || distance(q, c2, a2) < margin || y < margin) continue;
                out.push_back(A + q.x() * e1 + q.y() * e2);
            }
        }
    }
    return out;
}

// Greedy Poisson-disk thinning: candidates are accepted in order unless an accepted one is closer than
// `minDistance`. Vertices and edges come first, so sharp features keep their samples; skinny triangles
// (fans, slivers) do not oversample the surface.
std::vector<Vec3d> thin(const std::vector<Vec3d>& candidates, double minDistance) {
    PointHash accepted(minDistance);
    std::vector<Vec3d> out;
    for (const Vec3d& p : candidates)
        if (!accepted.anyWithin(p, minDistance)) {
            accepted.insert(p);
            out.push_back(p);
        }
    return out;
}

}  // namespace

std::vector<Vec3d> sampleMeshSurface(const TriangleMesh& input, double d, double inset) {
    // Dense candidates (d/2), thinned to a minimum distance of 0.8 d: about as many samples as a
    // hexagonal lattice of spacing d, whatever the triangulation.
    return thin(meshCandidates(insetMesh(input, inset), 0.5 * d), 0.8 * d);
}

std::vector<Vec3d> sampleSphereSurface(double radius, double d, double inset) {
    const double R = std::max(radius - inset, 0.0);
    // N points of area d² each.
    const int n = std::max(1, int(std::ceil(4 * M_PI * R * R / (d * d))));
    std::vector<Vec3d> out;
    out.reserve(n);
    const double golden = M_PI * (3 - std::sqrt(5.0));
    for (int k = 0; k < n; ++k) {
        const double y = 1 - 2 * (k + 0.5) / n, s = std::sqrt(std::max(0.0, 1 - y * y));
        out.emplace_back(R * s * std::cos(golden * k), R * y, R * s * std::sin(golden * k));
    }
    return out;
}

std::vector<Vec3d> sampleCircleOutline(double radius, double d, double inset) {
    const double R = std::max(radius - inset, 0.0);
    const int n = std::max(3, int(std::ceil(2 * M_PI * R / d)));
    std::vector<Vec3d> out;
    for (int k = 0; k < n; ++k) out.emplace_back(R * std::cos(2 * M_PI * k / n), R * std::sin(2 * M_PI * k / n), 0);
    return out;
}

}  // namespace swirl
