#include "app/render/preview.h"

#include <BulletCollision/CollisionShapes/btBvhTriangleMeshShape.h>
#include <BulletCollision/CollisionShapes/btTriangleIndexVertexArray.h>
#include <openvdb/tools/RayIntersector.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

namespace swirl {

namespace {

// Linear [0, 1] to an sRGB byte (gamma 2.2 is close enough for a preview).
std::uint8_t toByte(double linear) {
    const double c = std::pow(std::clamp(linear, 0.0, 1.0), 1.0 / 2.2);
    return std::uint8_t(std::lround(255.0 * c));
}

// Möller–Trumbore, two-sided: the ray parameter of the hit, if any, beyond `tMin`.
std::optional<double> hitTriangle(const Vec3d& o, const Vec3d& d, const std::array<Vec3d, 3>& tri, double tMin) {
    const Vec3d e1 = tri[1] - tri[0], e2 = tri[2] - tri[0];
    const Vec3d pv = d.cross(e2);
    const double det = e1.dot(pv);
    if (std::abs(det) < 1e-14) return std::nullopt;
    const double inv = 1.0 / det;
    const Vec3d tv = o - tri[0];
    const double u = tv.dot(pv) * inv;
    if (u < 0 || u > 1) return std::nullopt;
    const Vec3d qv = tv.cross(e1);
    const double v = d.dot(qv) * inv;
    if (v < 0 || u + v > 1) return std::nullopt;
    const double t = e2.dot(qv) * inv;
    if (t <= tMin) return std::nullopt;
    return t;
}

}  // namespace

// One mesh's triangles in a bounding-volume tree (Bullet's quantized BVH, btBvhTriangleMeshShape), so that a ray
// tests only the triangles whose boxes it crosses, not every triangle of a body whose bounding box it enters. The
// tree's float boxes are rounded outwards; the hit itself is the exact double test above, and ties go to the lower
// index, as in a sweep over all triangles in order, so the picture is the one that sweep draws.
class TriangleTree {
public:
    explicit TriangleTree(const std::vector<std::array<Vec3d, 3>>& triangles) : triangles_(triangles) {
        static_assert(sizeof(std::array<Vec3d, 3>) == 9 * sizeof(double), "the tree reads the triangles as doubles");
        const std::size_t n = triangles_.size();
        if (n == 0) return;
        indices_.resize(3 * n);
        for (std::size_t k = 0; k < 3 * n; ++k) indices_[k] = int(k);
        btIndexedMesh part;  // Bullet reads our doubles in place: three unshared vertices per triangle
        part.m_numTriangles = int(n);
        part.m_triangleIndexBase = reinterpret_cast<const unsigned char*>(indices_.data());
        part.m_triangleIndexStride = 3 * int(sizeof(int));
        part.m_numVertices = int(3 * n);
        part.m_vertexBase = reinterpret_cast<const unsigned char*>(triangles_.data());
        part.m_vertexStride = int(sizeof(Vec3d));
        part.m_vertexType = PHY_DOUBLE;
        array_ = std::make_unique<btTriangleIndexVertexArray>();
        array_->addIndexedMesh(part, PHY_INTEGER);
        shape_ = std::make_unique<btBvhTriangleMeshShape>(array_.get(), true);
    }
    // The nearest triangle the ray o + t d hits with t < best (t < far when best is infinite): sets best and
    // returns its index, or returns `none` and leaves best as it was. Re-entrant: the tree is only read.
    static constexpr std::size_t none = std::size_t(-1);
    std::size_t nearest(const Vec3d& o, const Vec3d& d, double& best, double far) const {
        struct Visit : btTriangleCallback {
            const std::vector<std::array<Vec3d, 3>>* triangles;
            Vec3d o, d;
            double best;
            std::size_t hit = none;
            void processTriangle(btVector3*, int, int index) override {
                const std::size_t k = std::size_t(index);
                if (auto t = hitTriangle(o, d, (*triangles)[k], 1e-9);
                    t && (*t < best || (*t == best && hit != none && k < hit)))
                    best = *t, hit = k;
            }
        } visit;
        if (!shape_) return none;
        visit.triangles = &triangles_, visit.o = o, visit.d = d, visit.best = best;
        shape_->performRaycast(&visit, bt(o), bt(o + std::min(best, far) * d));
        if (visit.hit != none) best = visit.best;
        return visit.hit;
    }

    const std::vector<std::array<Vec3d, 3>>& triangles() const { return triangles_; }

private:
    static btVector3 bt(const Vec3d& v) { return btVector3(btScalar(v[0]), btScalar(v[1]), btScalar(v[2])); }
    std::vector<std::array<Vec3d, 3>> triangles_;  // the mesh's, copied: a tree outlives the frame's meshes
    std::vector<int> indices_;
    std::unique_ptr<btTriangleIndexVertexArray> array_;
    std::unique_ptr<btBvhTriangleMeshShape> shape_;  // performRaycast only reads it, but is not const
};

PreviewMeshTrees::PreviewMeshTrees() = default;
PreviewMeshTrees::~PreviewMeshTrees() = default;

std::vector<const TriangleTree*> PreviewMeshTrees::treesFor(const std::vector<PreviewMesh>& meshes) {
    std::vector<std::unique_ptr<TriangleTree>> kept;
    std::vector<const TriangleTree*> out;
    for (const PreviewMesh& m : meshes) {
        auto same = std::find_if(trees_.begin(), trees_.end(), [&](const std::unique_ptr<TriangleTree>& t) {
            return t && t->triangles() == m.triangles;
        });
        kept.push_back(same != trees_.end() ? std::move(*same) : std::make_unique<TriangleTree>(m.triangles));
        out.push_back(kept.back().get());
    }
    trees_ = std::move(kept);
    return out;
}

namespace {

// The camera's axes and the rays through its pixels; lights fixed to it, so any camera position gives a readable
// picture: key from the upper left behind the viewer, fill from the viewer.
struct CameraFrame {
    Vec3d position, forward, right, up, key;
    double tanHalf, aspect;
    int width, height;

    CameraFrame(const PreviewCamera& cam, int w, int h) : position(cam.position), width(w), height(h) {
        forward = (cam.lookAt - cam.position).normalized();
        right = forward.cross(cam.up);
        if (right.norm() < 1e-12) right = forward.unitOrthogonal();  // up parallel to the view: any sideways axis
        right.normalize();
        up = right.cross(forward);
        tanHalf = std::tan(0.5 * cam.fovDegrees * M_PI / 180.0);
        aspect = double(width) / height;
        key = (-0.45 * right + 0.75 * up - 0.5 * forward).normalized();
    }
    Vec3d rayThrough(int x, int y) const {
        const double sx = (2.0 * (x + 0.5) / width - 1.0) * tanHalf * aspect;
        const double sy = (1.0 - 2.0 * (y + 0.5) / height) * tanHalf;
        return (forward + sx * right + sy * up).normalized();
    }
};

// The nearest surface a ray meets: its distance (infinite for none), normal and colour; the water is glossy.
struct Hit {
    double distance = std::numeric_limits<double>::infinity();
    Vec3d normal = Vec3d::Zero(), base = Vec3d::Zero();
    bool glossy = false;
};

// Diffuse key and fill light with a specular highlight on the water; a soft vertical gradient where nothing is hit.
Vec3d shade(const CameraFrame& cam, Hit hit, const Vec3d& d, int y) {
    if (!std::isfinite(hit.distance)) {
        const double s = double(y) / std::max(1, cam.height - 1);
        return (1 - s) * Vec3d(0.20, 0.21, 0.25) + s * Vec3d(0.06, 0.06, 0.07);
    }
    if (hit.normal.dot(d) > 0) hit.normal = -hit.normal;  // two-sided
    const double diffuse = std::max(0.0, hit.normal.dot(cam.key));
    const double fill = std::max(0.0, -hit.normal.dot(d));
    Vec3d c = hit.base * (0.12 + 0.7 * diffuse + 0.25 * fill);
    if (hit.glossy) {
        const double spec = std::pow(std::max(0.0, hit.normal.dot((cam.key - d).normalized())), 60.0);
        c += Vec3d::Constant(0.5 * spec);
    }
    return c;
}

}  // namespace

Image renderPreview(const openvdb::FloatGrid* surface, const std::vector<PreviewMesh>& meshes,
                    const PreviewCamera& camera, int width, int height, PreviewMeshTrees* cache) {
    using Intersector = openvdb::tools::LevelSetRayIntersector<openvdb::FloatGrid>;
    using Ray = Intersector::RayType;
    Image img;
    img.width = width;
    img.height = height;
    img.rgb.assign(std::size_t(width) * height * 3, 0);
    const CameraFrame cam(camera, width, height);
    const Vec3d water(0.18, 0.45, 0.85);

    std::unique_ptr<Intersector> prototype;
    if (surface && surface->activeVoxelCount() > 0) prototype = std::make_unique<Intersector>(*surface);
    PreviewMeshTrees ownTrees;
    const std::vector<const TriangleTree*> trees = (cache ? *cache : ownTrees).treesFor(meshes);
    double far = 0;  // beyond every mesh: the rays' length in the trees
    for (const PreviewMesh& m : meshes)
        for (auto& t : m.triangles)
            for (auto& v : t) far = std::max(far, 2 * (v - cam.position).norm() + 1);

    tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& rows) {
        std::optional<Intersector> inter;
        if (prototype) inter.emplace(*prototype);  // its accessors are per thread
        for (int y = rows.begin(); y != rows.end(); ++y)
            for (int x = 0; x < width; ++x) {
                const Vec3d d = cam.rayThrough(x, y);
                Hit hit;
                if (inter) {
                    Ray ray(openvdb::Vec3d(cam.position[0], cam.position[1], cam.position[2]),
                            openvdb::Vec3d(d[0], d[1], d[2]));
                    openvdb::Vec3d xyz, n;
                    double t;
                    if (inter->intersectsWS(ray, xyz, n, t) && n.length() > 0) {
                        n.normalize();
                        hit = {(Vec3d(xyz[0], xyz[1], xyz[2]) - cam.position).norm(), Vec3d(n[0], n[1], n[2]), water, true};
                    }
                }
                for (std::size_t m = 0; m < meshes.size(); ++m)
                    if (const std::size_t k = trees[m]->nearest(cam.position, d, hit.distance, far); k != TriangleTree::none) {
                        const auto& tri = meshes[m].triangles[k];
                        hit.normal = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalized();
                        hit.base = meshes[m].colour;
                        hit.glossy = false;
                    }
                const Vec3d c = shade(cam, hit, d, y);
                std::uint8_t* px = img.pixel(x, y);
                for (int k = 0; k < 3; ++k) px[k] = toByte(c[k]);
            }
    });
    return img;
}

}  // namespace swirl
