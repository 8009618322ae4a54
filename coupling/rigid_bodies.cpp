// Building the rigid bodies: the settings checks, one builder per shape (geometry in the shape-local frame,
// mass properties, boundary samples in the principal frame, Bullet collider), mass, the pose at t = 0,
// motors, the tank walls as colliders; and the overlap test that keeps the initial fluid out of bodies.
#include "coupling/rigid_coupling_internal.h"

#include "fluid/boundary.h"

#include <BulletCollision/CollisionShapes/btShapeHull.h>
#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <map>
#include <tuple>

namespace swirl {

using rigid_internal::Body;
using rigid_internal::World;

const char* bodyMotionName(BodyMotion m) {
    switch (m) {
        case BodyMotion::Static: return "static";
        case BodyMotion::Dynamic: return "dynamic";
        case BodyMotion::Kinematic: return "kinematic";
        case BodyMotion::Motor: return "motor";
    }
    return "?";
}

BodyError::BodyError(std::size_t body, const std::string& name, Setting setting, const std::string& problem,
                     const std::string& logPrefix)
    : MeshError(logPrefix + "body '" + name + "': " + problem), body(body), setting(setting), problem(problem) {}

void validateBodySettings(const RigidBodySettings& spec, int dimension, std::size_t index, const std::string& logPrefix) {
    auto fail = [&](BodyError::Setting setting, const std::string& problem) {
        throw BodyError(index, spec.name, setting, problem, logPrefix);
    };
    // 2D bodies are extruded 1 m in z: a cylinder or a mesh has no such cross-section.
    if (dimension == 2 && (spec.shape == BodyShape::Mesh || spec.shape == BodyShape::Cylinder))
        fail(BodyError::Setting::Shape, "2D scenes take \"box\", \"sphere\" (a disc) and \"plane\" (a segment) bodies");
    const Vec3d& h = spec.halfExtents;
    if (spec.shape == BodyShape::Plane) {
        if (!(h.x() > 0) || (dimension == 3 && !(h.z() > 0)))
            fail(BodyError::Setting::Size, dimension == 3 ? "a plane needs a positive size in x and z"
                                                          : "a plane (a segment in 2D) needs a positive size in x");
        if (spec.motion == BodyMotion::Dynamic || spec.motion == BodyMotion::Motor)
            fail(BodyError::Setting::Motion, "a plane has no volume: it can be static or kinematic only");
    }
    if (spec.shape == BodyShape::Box)
        for (int a = 0; a < dimension; ++a)  // 2D: the depth is 1 m whatever z says
            if (!(h[a] > 0)) fail(BodyError::Setting::Size, "every edge length must be positive");
    // Bullet integrates dynamic and motor bodies: they need a mass (kinematic ones are driven, static ones fixed).
    if ((spec.motion == BodyMotion::Dynamic || spec.motion == BodyMotion::Motor) && (spec.density > 0) == (spec.mass > 0))
        fail(BodyError::Setting::Mass, std::string("a ") + bodyMotionName(spec.motion) +
                                           " body needs exactly one of density (kg/m³) and mass (kg), both positive");
}

namespace {

// Collider sizes common to every body, from the world settings.
struct Colliders {
    int dim;
    double r, spacing;  // particle radius and sampling spacing 2r, m
    // Bullet's default collision margin (4 cm) is larger than many bodies here; one particle radius is the
    // resolution the fluid sees anyway.
    btScalar margin;
    // Each collider grows by half the contact gap, so two surfaces meet with the gap between them.
    double grow;
    Vec3d growth;  // grow on every axis; 2D shapes keep their 1 m of depth
};

Colliders collidersFor(const RigidWorldSettings& s) {
    Colliders z;
    z.dim = s.dimension;
    z.r = s.particleRadius;
    z.spacing = 2 * z.r;
    z.margin = btScalar(std::max(0.5 * z.r, 1e-4));
    z.grow = 0.5 * (s.contactGap >= 0 ? s.contactGap : z.spacing);
    z.growth = Vec3d(z.grow, z.grow, z.dim == 2 ? 0 : z.grow);
    return z;
}

// The same static mesh at the same scale and inset (three dragons) is sampled once: (file, scale, inset) →
// the first body that uses it.
using StaticMeshes = std::map<std::tuple<std::string, double, double>, std::size_t>;

// Each builder sets the shape-local mesh, volume, principal moments per unit mass (and, for a mesh, centre of
// mass and principal axes) and the samples, and appends the collider to W.shapes. Box, sphere and cylinder
// moments are the textbook solids'; a 2D body is the 1 m deep extrusion.

void buildBox(Body& b, const Colliders& z, World& W) {
    Vec3d h = b.s.halfExtents;
    if (z.dim == 2) h.z() = 0.5;  // 1 m of depth
    b.shapeMesh = makeBoxMesh(h);
    b.volume = 8 * h.x() * h.y() * h.z();
    b.inertia = Vec3d(h.y() * h.y() + h.z() * h.z(), h.x() * h.x() + h.z() * h.z(), h.x() * h.x() + h.y() * h.y()) / 3.0;
    const Vec3d in = (h - Vec3d::Constant(b.inset)).cwiseMax(Vec3d::Zero());
    BoxWall box{Aabb{-in, in}, false};
    if (z.dim == 2) box.box.min.z() = box.box.max.z() = 0;
    for (const Vec3& p : sampleBoxSurface(box, z.spacing, z.dim)) b.samples.push_back(p.cast<double>());
    W.shapes.push_back(std::make_unique<btBoxShape>(btv(h + z.growth)));
}

// A sphere; in 2D a disc (a cylinder along z, 1 m deep).
void buildSphere(Body& b, const Colliders& z, World& W) {
    const double R = b.s.radius, grow = z.grow;
    b.shapeMesh = makeSphereMesh(R, 3);
    if (z.dim == 2) {
        b.volume = M_PI * R * R;
        b.inertia = Vec3d(R * R / 4 + 1.0 / 12, R * R / 4 + 1.0 / 12, R * R / 2);
        b.samples = sampleCircleOutline(R, z.spacing, b.inset);
        W.shapes.push_back(std::make_unique<btCylinderShapeZ>(btVector3(btScalar(R + grow), btScalar(R + grow), btScalar(0.5))));
    } else {
        b.volume = 4.0 / 3 * M_PI * R * R * R;
        b.inertia = Vec3d::Constant(0.4 * R * R);
        b.samples = sampleSphereSurface(R, z.spacing, b.inset);
        W.shapes.push_back(std::make_unique<btSphereShape>(btScalar(R + grow)));
    }
}

// A sheet in the local xz plane facing +y (2D: a segment along x). It has no volume or mass (it is static or
// kinematic) and its samples lie on it; its collider is a box half a particle radius thick.
void buildPlane(Body& b, const Colliders& z, World& W) {
    const double hx = b.s.halfExtents.x(), hz = z.dim == 2 ? 0.5 : b.s.halfExtents.z();
    TriangleMesh sheet;
    sheet.vertices = {{-hx, 0, -hz}, {hx, 0, -hz}, {hx, 0, hz}, {-hx, 0, hz}};
    sheet.triangles = {{0, 2, 1}, {0, 3, 2}};  // facing +y
    b.shapeMesh = sheet;
    b.inset = 0;
    if (z.dim == 2) {
        const int n = std::max(1, int(std::ceil(2 * hx / z.spacing - 1e-9)));
        for (int k = 0; k <= n; ++k) b.samples.emplace_back(-hx + 2 * hx * k / n, 0, 0);
    } else {
        b.samples = sampleMeshSurface(sheet, z.spacing, 0.0);
    }
    W.shapes.push_back(std::make_unique<btBoxShape>(btv(Vec3d(hx, 0.5 * z.r, hz) + z.growth)));
}

// Axis along the local y.
void buildCylinder(Body& b, const Colliders& z, World& W) {
    const double R = b.s.radius, h = b.s.halfHeight, grow = z.grow;
    b.shapeMesh = makeCylinderMesh(R, h, std::max(24, int(std::ceil(2 * M_PI * R / z.spacing))));
    b.volume = M_PI * R * R * 2 * h;
    const double side = (3 * R * R + 4 * h * h) / 12;
    b.inertia = Vec3d(side, R * R / 2, side);
    b.samples = sampleMeshSurface(b.shapeMesh, z.spacing, b.inset);
    W.shapes.push_back(std::make_unique<btCylinderShape>(btVector3(btScalar(R + grow), btScalar(h + grow), btScalar(R + grow))));
}

// The mesh file, scaled to m; a moving body's must be closed, since its volume, centre of mass and inertia
// come from it. A closed mesh sets them (principal axes right-handed); an open static one (terrain) is a sheet.
// Returns what makes the mesh open ("" if closed). Throws MeshError (the caller names the body).
std::string loadBodyMesh(Body& b, TriangleMesh& m) {
    const RigidBodySettings& spec = b.s;
    m = loadMesh(spec.meshFile);
    m.transform(spec.scale, Eigen::Matrix3d::Identity(), Vec3d::Zero());
    const std::string problem = closednessProblem(m);
    if (!problem.empty() && spec.motion != BodyMotion::Static)
        throw MeshError(spec.meshFile + ": a " + bodyMotionName(spec.motion) +
                        " body needs a closed mesh (its volume and inertia come from it): " + problem);
    const MassProperties mp = computeMassProperties(m);
    if (problem.empty() && mp.volume <= 0)
        throw MeshError(spec.meshFile + ": the mesh encloses no volume (are its faces inside out?)");
    if (problem.empty()) {
        b.volume = mp.volume;
        b.com = mp.centreOfMass;
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(mp.inertiaPerDensity / mp.volume);
        b.inertia = eigen.eigenvalues();
        b.principal = eigen.eigenvectors();
        if (b.principal.determinant() < 0) b.principal.col(2) *= -1;
    }
    return problem;
}

// A mesh body. Static: its exact triangle mesh (BVH) collides and answers the inside test; a moving body
// collides as the convex hull of its vertices (simplified by btShapeHull; see rigid_coupling.h). Returns the
// collider when it is shared with an earlier body using the same static mesh, else null (the collider is
// then the last of W.shapes).
btCollisionShape* buildMesh(Body& b, const Colliders& z, World& W, StaticMeshes& cache, const std::vector<Body>& built) {
    const RigidBodySettings& spec = b.s;
    if (spec.motion == BodyMotion::Static) {
        const auto key = std::make_tuple(spec.meshFile, spec.scale, b.inset);
        auto hit = cache.find(key);
        if (hit != cache.end()) {
            const Body& same = built[hit->second];
            b.volume = same.volume, b.com = same.com, b.inertia = same.inertia, b.principal = same.principal;
            b.shapeMesh = same.shapeMesh;
            b.samples = same.samples;
            b.sampleHash = same.sampleHash;
            b.bvh = same.bvh;
            return same.bvh;
        }
        cache[key] = built.size();
    }
    TriangleMesh m;
    const std::string open = loadBodyMesh(b, m);
    b.shapeMesh = m;
    b.samples = sampleMeshSurface(m, z.spacing, open.empty() ? b.inset : 0.0);  // an open sheet: where it is
    for (Vec3d& p : b.samples) p = b.principal.transpose() * (p - b.com);
    W.meshes.push_back(std::make_unique<btTriangleMesh>());
    for (const auto& t : m.triangles)
        W.meshes.back()->addTriangle(btv(m.vertices[t[0]]), btv(m.vertices[t[1]]), btv(m.vertices[t[2]]));
    W.shapes.push_back(std::make_unique<btBvhTriangleMeshShape>(W.meshes.back().get(), true));
    b.bvh = static_cast<btBvhTriangleMeshShape*>(W.shapes.back().get());
    if (spec.motion != BodyMotion::Static) {
        // Convex hull of the vertices in the principal frame, simplified for contact.
        btConvexHullShape full;
        for (const Vec3d& p : m.vertices) full.addPoint(btv(b.principal.transpose() * (p - b.com)), false);
        full.recalcLocalAabb();
        btShapeHull hull(&full);
        hull.buildHull(z.margin);
        auto convex = std::make_unique<btConvexHullShape>();
        for (int k = 0; k < hull.numVertices(); ++k) convex->addPoint(hull.getVertexPointer()[k], false);
        convex->recalcLocalAabb();
        W.shapes.push_back(std::move(convex));
    }
    return nullptr;
}

// One body's geometry, mass properties, samples (and their hash for the overlap test) and collider, which
// W owns. Throws MeshError (the caller names the body).
btCollisionShape* buildShape(Body& b, const Colliders& z, World& W, StaticMeshes& cache, const std::vector<Body>& built) {
    btCollisionShape* shared = nullptr;
    switch (b.s.shape) {
        case BodyShape::Box: buildBox(b, z, W); break;
        case BodyShape::Sphere: buildSphere(b, z, W); break;
        case BodyShape::Plane: buildPlane(b, z, W); break;
        case BodyShape::Cylinder: buildCylinder(b, z, W); break;
        case BodyShape::Mesh: shared = buildMesh(b, z, W, cache, built); break;
    }
    if (b.samples.empty()) throw MeshError("the body is too small to sample at particle radius " + std::to_string(z.r) + " m");
    btCollisionShape* shape = shared ? shared : W.shapes.back().get();
    // Boxes, cylinders and spheres hold their margin inside the dimensions (grown above); a hull or a
    // triangle mesh collides with its margin around it, so there the margin is the growth.
    if (b.s.shape == BodyShape::Mesh)
        shape->setMargin(btScalar(std::max<double>(z.grow, 1e-4)));
    else
        shape->setMargin(std::min(shape->getMargin(), z.margin));
    if (!shared) {  // a shared mesh copied its hash
        std::vector<Vec3d> shapeSamples;
        for (const Vec3d& p : b.samples) shapeSamples.push_back(b.principal * p + b.com);
        b.sampleHash = PointHash(z.spacing);
        for (const Vec3d& p : shapeSamples) b.sampleHash.insert(p);
    }
    return shape;
}

// Dynamic and motor bodies: the given mass, or density × volume (validateBodySettings: exactly one is given).
void setMass(Body& b) {
    if (b.s.motion == BodyMotion::Dynamic || b.s.motion == BodyMotion::Motor)
        b.mass = b.s.mass > 0 ? b.s.mass : b.s.density * b.volume;
}

// The pose and velocities at t = 0, principal frame → world.
void placeAtStart(Body& b, int dim) {
    const RigidBodySettings& spec = b.s;
    b.R = spec.rotation * b.principal;
    b.c = spec.rotation * b.com + spec.position;
    b.R0 = b.R;
    b.c0 = b.c;
    b.v = spec.linearVelocity;
    b.w = spec.angularVelocity;
    if (spec.motion == BodyMotion::Motor && b.w.isZero()) {
        // A motor starts at its target speed (its hinge motor would impose it in the first Bullet step
        // anyway): the samples carry their real velocity from the first step on, and the CFL step sees
        // the blade tips (a 1500 RPM paddle turned 0.8 rad in a first step sized for fluid at rest).
        b.w = spec.motor.axis.normalized() * spec.motor.angularSpeed();
        const Vec3d pivot = spec.motor.pivotAtCentre ? b.c : spec.motor.pivot;
        b.v += b.w.cross(b.c - pivot);
    }
    if (dim == 2) b.v.z() = 0, b.w.x() = b.w.y() = 0;
}

// A motor's hinge to the world, through its pivot along its axis, with feedback for the motor torque.
void addHinge(Body& b, World& W) {
    const RigidBodySettings& spec = b.s;
    const Vec3d axisWorld = spec.motor.axis.normalized();
    const Vec3d pivotWorld = spec.motor.pivotAtCentre ? b.c : spec.motor.pivot;
    const Vec3d pivotLocal = b.R.transpose() * (pivotWorld - b.c);
    const Vec3d axisLocal = b.R.transpose() * axisWorld;
    b.motorAxisLocal = axisLocal;
    auto hinge = std::make_unique<btHingeConstraint>(*b.rigid, btv(pivotLocal), btv(axisLocal));
    b.feedback = std::make_unique<btJointFeedback>();
    hinge->setJointFeedback(b.feedback.get());
    hinge->enableFeedback(true);
    b.hinge = hinge.get();
    W.world.addConstraint(hinge.get(), true);
    W.constraints.push_back(std::move(hinge));
}

// The body in Bullet's world at its pose (a kinematic body's already placed at t = 0).
void addToWorld(Body& b, btCollisionShape* shape, World& W, int dim) {
    const RigidBodySettings& spec = b.s;
    btTransform t;
    t.setBasis(btm(b.R));
    t.setOrigin(btv(b.c));
    if (spec.motion == BodyMotion::Static) {
        // Static meshes collide as the exact triangle mesh, which lives in the shape-local frame.
        btTransform ts;
        ts.setBasis(btm(spec.rotation));
        ts.setOrigin(btv(spec.position));
        btCollisionShape* collider = b.bvh ? b.bvh : shape;
        b.rigid = W.add(collider, 0, btVector3(0, 0, 0), b.bvh ? ts : t, spec.friction, spec.restitution, World::kFixed);
    } else if (spec.motion == BodyMotion::Kinematic) {
        b.rigid = W.add(shape, 0, btVector3(0, 0, 0), t, spec.friction, spec.restitution, World::kMoving);
        b.rigid->setCollisionFlags(b.rigid->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
        b.rigid->setActivationState(DISABLE_DEACTIVATION);
    } else {
        b.rigid = W.add(shape, b.mass, btv(b.mass * b.inertia), t, spec.friction, spec.restitution,
                        spec.motion == BodyMotion::Motor ? World::kMotor : World::kMoving);
        b.rigid->setActivationState(DISABLE_DEACTIVATION);  // fluid forces are external: never sleep
        b.rigid->setLinearVelocity(btv(b.v));
        b.rigid->setAngularVelocity(btv(b.w));
        if (dim == 2) {
            b.rigid->setLinearFactor(btVector3(1, 1, 0));
            b.rigid->setAngularFactor(btVector3(0, 0, 1));
        }
        if (spec.motion == BodyMotion::Motor) addHinge(b, W);
    }
}

// Tank walls and wall blocks as static colliders; a tank's walls are slabs outside its inner faces.
void addWallColliders(const RigidWorldSettings& s, const Colliders& z, World& W) {
    const int dim = z.dim;
    for (const TankWall& wall : s.walls) {
        const Vec3d lo = wall.box.min, hi = wall.box.max;
        const double thick = std::max(0.1 * (hi - lo).head(dim).maxCoeff(), 10 * z.r);
        std::vector<Aabb> blocks;
        if (!wall.inside) {
            blocks.push_back(wall.box);
        } else {
            for (int a = 0; a < dim; ++a) {
                Aabb low = wall.box.expanded(thick), high = wall.box.expanded(thick);
                low.max[a] = lo[a];
                high.min[a] = hi[a];
                blocks.push_back(low);
                if (!(a == 1 && wall.openTop)) blocks.push_back(high);
            }
        }
        for (Aabb blk : blocks) {
            blk = blk.expanded(z.grow);
            if (dim == 2) blk.min.z() = -1, blk.max.z() = 1;
            W.shapes.push_back(std::make_unique<btBoxShape>(btv(0.5 * (blk.max - blk.min))));
            btTransform t;
            t.setIdentity();
            t.setOrigin(btv(0.5 * (blk.max + blk.min)));
            W.add(W.shapes.back().get(), 0, btVector3(0, 0, 0), t, 0.5, 0, World::kFixed);
        }
    }
}

// Counts the triangles a ray crosses (Bullet calls back once per hit).
struct HitCounter : btTriangleRaycastCallback {
    int hits = 0;
    HitCounter(const btVector3& from, const btVector3& to) : btTriangleRaycastCallback(from, to) {}
    btScalar reportHit(const btVector3&, btScalar, int, int) override {
        ++hits;
        return btScalar(1);  // keep going: all hits, not the closest
    }
};

}  // namespace

RigidCoupling::RigidCoupling(RigidWorldSettings world, std::vector<RigidBodySettings> bodies, std::string logPrefix)
    : settings_(std::move(world)), world_(std::make_unique<World>()) {
    const int dim = settings_.dimension;
    for (std::size_t k = 0; k < bodies.size(); ++k) validateBodySettings(bodies[k], dim, k, logPrefix);
    World& W = *world_;
    W.world.setGravity(btv(settings_.gravity));  // before the bodies: each takes the world's gravity when added
    const Colliders sizes = collidersFor(settings_);
    StaticMeshes staticMeshes;
    for (std::size_t k = 0; k < bodies.size(); ++k) {
        Body b;
        b.s = bodies[k];
        b.inset = b.s.surfaceInset >= 0 ? b.s.surfaceInset : akinciWallOffset(sizes.r, dim);  // as the walls' samples
        btCollisionShape* shape = nullptr;
        try {
            shape = buildShape(b, sizes, W, staticMeshes, bodies_);
            b.shapeBounds = b.shapeMesh.bounds();
        } catch (const MeshError& e) {  // the builders say what is wrong; the body is named here
            throw BodyError(k, b.s.name, BodyError::Setting::None, e.what(), logPrefix);
        }
        setMass(b);
        placeAtStart(b, dim);
        if (b.s.motion == BodyMotion::Kinematic) rigid_internal::placeKinematic(b, 0.0, dim);  // where its path starts
        addToWorld(b, shape, W, dim);
        anyMoving_ |= b.moves();
        bodies_.push_back(std::move(b));
    }
    addWallColliders(settings_, sizes, W);
    force_.assign(bodies_.size(), Vec3d::Zero());
    moment_.assign(bodies_.size(), Vec3d::Zero());
    restartAverages();
    readStates();
}

RigidCoupling::~RigidCoupling() = default;

bool RigidCoupling::overlapsBody(const Vec3d& p, double margin) const {
    for (const Body& b : bodies_) {
        // Into the shape-local frame.
        const Vec3d q = b.s.rotation.transpose() * (p - b.s.position);
        const int dim = settings_.dimension;
        switch (b.s.shape) {
            case BodyShape::Box: {
                const Vec3d h = b.s.halfExtents + Vec3d::Constant(margin);
                if (std::abs(q.x()) < h.x() && std::abs(q.y()) < h.y() && (dim == 2 || std::abs(q.z()) < h.z())) return true;
                break;
            }
            case BodyShape::Sphere: {
                const double R = b.s.radius + margin;
                const Vec3d qq = dim == 2 ? Vec3d(q.x(), q.y(), 0) : q;
                if (qq.squaredNorm() < R * R) return true;
                break;
            }
            case BodyShape::Plane: {
                // A sheet: keep fluid as far from it as from a calibrated wall layer.
                const double layer = akinciWallOffset(settings_.particleRadius, dim) + margin;
                if (std::abs(q.x()) < b.s.halfExtents.x() + margin && std::abs(q.y()) < layer &&
                    (dim == 2 || std::abs(q.z()) < b.s.halfExtents.z() + margin))
                    return true;
                break;
            }
            case BodyShape::Cylinder: {
                const double R = b.s.radius + margin;
                if (std::abs(q.y()) < b.s.halfHeight + margin && q.x() * q.x() + q.z() * q.z() < R * R) return true;
                break;
            }
            case BodyShape::Mesh: {
                // Near the surface: closer to a sample than inset + margin. Samples on the surface itself
                // (inset 0, thin parts) still keep fluid as far as a calibrated wall layer does.
                const double layer = std::max(b.inset, akinciWallOffset(settings_.particleRadius, dim));
                if (b.sampleHash.anyWithin(q, layer + margin)) return true;
                const Aabb& box = b.shapeBounds;
                if (!box.contains(q)) break;
                // Inside: a ray to beyond the bounding box crosses the surface an odd number of times. The
                // slightly skewed direction avoids rays that run exactly along edges of axis-aligned meshes.
                const Vec3d dir = Vec3d(1, 0.0123, 0.0071).normalized();
                const Vec3d to = q + dir * (2 * (box.max - box.min).norm() + 1);
                HitCounter hits(btv(q), btv(to));
                b.bvh->performRaycast(&hits, btv(q), btv(to));
                if (hits.hits % 2 == 1) return true;
                break;
            }
        }
    }
    return false;
}

}  // namespace swirl
