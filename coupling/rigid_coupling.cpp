#include "coupling/rigid_coupling.h"

#include "coupling/surface_sampling.h"
#include "fluid/boundary.h"
#include "fluid/simulation.h"

#include <btBulletDynamicsCommon.h>
#include <BulletCollision/CollisionShapes/btShapeHull.h>
#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>
#include <tuple>
#include <unordered_map>

namespace swirl {

namespace {

btVector3 btv(const Vec3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }
Vec3d eig(const btVector3& v) { return Vec3d(v.x(), v.y(), v.z()); }
btMatrix3x3 btm(const Eigen::Matrix3d& m) {
    return btMatrix3x3(btScalar(m(0, 0)), btScalar(m(0, 1)), btScalar(m(0, 2)), btScalar(m(1, 0)), btScalar(m(1, 1)),
                       btScalar(m(1, 2)), btScalar(m(2, 0)), btScalar(m(2, 1)), btScalar(m(2, 2)));
}
Eigen::Matrix3d eig(const btMatrix3x3& m) {
    Eigen::Matrix3d r;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r(i, j) = m[i][j];
    return r;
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

const char* bodyMotionName(BodyMotion m) {
    switch (m) {
        case BodyMotion::Static: return "static";
        case BodyMotion::Dynamic: return "dynamic";
        case BodyMotion::Kinematic: return "kinematic";
        case BodyMotion::Motor: return "motor";
    }
    return "?";
}

struct RigidCoupling::Body {
    RigidBodySettings s;
    TriangleMesh shapeMesh;                                   // shape-local frame, m (for output)
    Eigen::Matrix3d principal = Eigen::Matrix3d::Identity();  // principal frame → shape-local
    Vec3d com{0, 0, 0};                                       // centre of mass in shape-local coordinates
    double volume = 0, mass = 0;
    Vec3d inertia{0, 0, 0};                                   // principal moments, kg m²
    std::vector<Vec3d> samples;                               // principal frame, m
    double reach = -1;  // m, the farthest sample from the centre of mass (velocity-driven bodies; set on first use)
    PointHash sampleHash;
    double inset = 0;
    std::size_t first = 0;                                    // first boundary particle
    // Bullet objects (owned by World).
    btRigidBody* rigid = nullptr;
    btBvhTriangleMeshShape* bvh = nullptr;
    btHingeConstraint* hinge = nullptr;
    std::unique_ptr<btJointFeedback> feedback;  // stable address for Bullet
    Vec3d motorAxisLocal{0, 0, 1};              // hinge axis in the principal frame
    // State at the current time, principal frame → world.
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Vec3d c{0, 0, 0}, v{0, 0, 0}, w{0, 0, 0};
    // Kinematic bodies: the state at t = 0.
    Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();
    Vec3d c0{0, 0, 0};
    bool moves() const { return s.motion != BodyMotion::Static; }
};

struct RigidCoupling::World {
    btDefaultCollisionConfiguration configuration;
    btCollisionDispatcher dispatcher{&configuration};
    // Brute-force pairs (a scene has tens of colliders): which pairs exist then depends on the poses alone.
    // The tree broadphase keeps a pair set that depends on when each body last left its fattened box, so a
    // run resumed from a checkpoint found pairs the uninterrupted run had not (measured: an empty manifold
    // more, once the contact gap grew the colliders).
    btSimpleBroadphase broadphase;
    btSequentialImpulseConstraintSolver solver;
    btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &configuration};
    std::vector<std::unique_ptr<btCollisionShape>> shapes;
    std::vector<std::unique_ptr<btTriangleMesh>> meshes;
    std::vector<std::unique_ptr<btDefaultMotionState>> motionStates;
    std::vector<std::unique_ptr<btRigidBody>> bodies;
    std::vector<std::unique_ptr<btTypedConstraint>> constraints;

    ~World() {
        for (auto& c : constraints) world.removeConstraint(c.get());
        for (auto& b : bodies) world.removeRigidBody(b.get());
    }

    // Collision groups. A motor is held by its hinge: touching a wall or a fixed body would only fight the
    // hinge (the contact gap grows the colliders, and a propeller's hull then rubbed the floor and stalled),
    // so motors collide with free and kinematic bodies and with each other only.
    static constexpr int kFixed = 1, kMoving = 2, kMotor = 4;
    static int maskOf(int group) { return group == kMoving ? (kFixed | kMoving | kMotor) : group == kFixed ? kMoving : (kMoving | kMotor); }

    btRigidBody* add(btCollisionShape* shape, double mass, const btVector3& inertia, const btTransform& t,
                     double friction, double restitution, int group) {
        motionStates.push_back(std::make_unique<btDefaultMotionState>(t));
        btRigidBody::btRigidBodyConstructionInfo info(btScalar(mass), motionStates.back().get(), shape, inertia);
        info.m_friction = btScalar(friction);
        info.m_restitution = btScalar(restitution);
        bodies.push_back(std::make_unique<btRigidBody>(info));
        world.addRigidBody(bodies.back().get(), group, maskOf(group));
        return bodies.back().get();
    }
};

RigidCoupling::RigidCoupling(RigidWorldSettings world, std::vector<RigidBodySettings> bodies, std::string logPrefix)
    : settings_(std::move(world)), world_(std::make_unique<World>()) {
    const int dim = settings_.dimension;
    const double r = settings_.particleRadius, spacing = 2 * r;
    World& W = *world_;
    W.world.setGravity(btv(settings_.gravity));
    // Bullet's default collision margin (4 cm) is larger than many bodies here; one particle radius is
    // the resolution the fluid sees anyway.
    const btScalar margin = btScalar(std::max(0.5 * r, 1e-4));
    // Each collider grows by half the contact gap, so two surfaces meet with the gap between them.
    const double grow = 0.5 * (settings_.contactGap >= 0 ? settings_.contactGap : spacing);
    const Vec3d growth(grow, grow, dim == 2 ? 0 : grow);  // 2D shapes keep their 1 m of depth

    std::map<std::tuple<std::string, double, double>, std::size_t> staticMeshes;  // → first body using it
    for (const RigidBodySettings& spec : bodies) {
        Body b;
        btCollisionShape* cachedShape = nullptr;
        b.s = spec;
        const std::string who = logPrefix + "body '" + spec.name + "'";
        if (dim == 2 && (spec.shape == BodyShape::Mesh || spec.shape == BodyShape::Cylinder))
            throw MeshError(who + ": 2D scenes take box, sphere (disc) and plane (segment) bodies");
        b.inset = spec.surfaceInset >= 0 ? spec.surfaceInset : akinciWallOffset(r, dim);

        // Geometry in the shape-local frame, mass properties, samples.
        btCollisionShape* shape = nullptr;
        switch (spec.shape) {
            case BodyShape::Box: {
                Vec3d h = spec.halfExtents;
                if (dim == 2) h.z() = 0.5;  // 1 m of depth
                b.shapeMesh = makeBoxMesh(h);
                b.volume = 8 * h.x() * h.y() * h.z();
                b.inertia = Vec3d(h.y() * h.y() + h.z() * h.z(), h.x() * h.x() + h.z() * h.z(), h.x() * h.x() + h.y() * h.y()) / 3.0;
                const Vec3d in = (h - Vec3d::Constant(b.inset)).cwiseMax(Vec3d::Zero());
                BoxWall box{Aabb{-in, in}, false};
                if (dim == 2) box.box.min.z() = box.box.max.z() = 0;
                for (const Vec3& p : sampleBoxSurface(box, spacing, dim)) b.samples.push_back(p.cast<double>());
                W.shapes.push_back(std::make_unique<btBoxShape>(btv(h + growth)));
                break;
            }
            case BodyShape::Sphere: {
                const double R = spec.radius;
                b.shapeMesh = makeSphereMesh(R, 3);
                if (dim == 2) {
                    b.volume = M_PI * R * R;
                    b.inertia = Vec3d(R * R / 4 + 1.0 / 12, R * R / 4 + 1.0 / 12, R * R / 2);
                    b.samples = sampleCircleOutline(R, spacing, b.inset);
                    W.shapes.push_back(std::make_unique<btCylinderShapeZ>(btVector3(btScalar(R + grow), btScalar(R + grow), btScalar(0.5))));
                } else {
                    b.volume = 4.0 / 3 * M_PI * R * R * R;
                    b.inertia = Vec3d::Constant(0.4 * R * R);
                    b.samples = sampleSphereSurface(R, spacing, b.inset);
                    W.shapes.push_back(std::make_unique<btSphereShape>(btScalar(R + grow)));
                }
                break;
            }
            case BodyShape::Plane: {
                if (spec.motion == BodyMotion::Dynamic || spec.motion == BodyMotion::Motor)
                    throw MeshError(who + ": a plane has no volume: it can be static or kinematic only");
                const double hx = spec.halfExtents.x(), hz = dim == 2 ? 0.5 : spec.halfExtents.z();
                TriangleMesh sheet;
                sheet.vertices = {{-hx, 0, -hz}, {hx, 0, -hz}, {hx, 0, hz}, {-hx, 0, hz}};
                sheet.triangles = {{0, 2, 1}, {0, 3, 2}};  // facing +y
                b.shapeMesh = sheet;
                b.inset = 0;
                if (dim == 2) {
                    const int n = std::max(1, int(std::ceil(2 * hx / spacing - 1e-9)));
                    for (int k = 0; k <= n; ++k) b.samples.emplace_back(-hx + 2 * hx * k / n, 0, 0);
                } else {
                    b.samples = sampleMeshSurface(sheet, spacing, 0.0);
                }
                W.shapes.push_back(std::make_unique<btBoxShape>(btv(Vec3d(hx, 0.5 * r, hz) + growth)));
                break;
            }
            case BodyShape::Cylinder: {
                const double R = spec.radius, h = spec.halfHeight;
                b.shapeMesh = makeCylinderMesh(R, h, std::max(24, int(std::ceil(2 * M_PI * R / spacing))));
                b.volume = M_PI * R * R * 2 * h;
                const double side = (3 * R * R + 4 * h * h) / 12;
                b.inertia = Vec3d(side, R * R / 2, side);
                b.samples = sampleMeshSurface(b.shapeMesh, spacing, b.inset);
                W.shapes.push_back(std::make_unique<btCylinderShape>(btVector3(btScalar(R + grow), btScalar(h + grow), btScalar(R + grow))));
                break;
            }
            case BodyShape::Mesh: {
                // The same static mesh at the same scale and inset (three dragons) is sampled once.
                const auto key = std::make_tuple(spec.meshFile, spec.scale, b.inset);
                if (spec.motion == BodyMotion::Static) {
                    auto hit = staticMeshes.find(key);
                    if (hit != staticMeshes.end()) {
                        const Body& same = bodies_[hit->second];
                        b.volume = same.volume, b.com = same.com, b.inertia = same.inertia, b.principal = same.principal;
                        b.shapeMesh = same.shapeMesh;
                        b.samples = same.samples;
                        b.sampleHash = same.sampleHash;
                        b.bvh = same.bvh;
                        cachedShape = same.bvh;
                        break;
                    }
                    staticMeshes[key] = bodies_.size();
                }
                TriangleMesh m;
                try {
                    m = loadMesh(spec.meshFile);
                } catch (const MeshError& e) {
                    throw MeshError(who + ": " + e.what());
                }
                m.transform(spec.scale, Eigen::Matrix3d::Identity(), Vec3d::Zero());
                const std::string problem = closednessProblem(m);
                if (!problem.empty() && spec.motion != BodyMotion::Static)
                    throw MeshError(who + ": " + spec.meshFile + ": a " + bodyMotionName(spec.motion) +
                                    " body needs a closed mesh (its volume and inertia come from it): " + problem);
                const MassProperties mp = computeMassProperties(m);
                if (problem.empty() && mp.volume <= 0)
                    throw MeshError(who + ": " + spec.meshFile + ": the mesh encloses no volume (are its faces inside out?)");
                if (problem.empty()) {
                    b.volume = mp.volume;
                    b.com = mp.centreOfMass;
                    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(mp.inertiaPerDensity / mp.volume);
                    b.inertia = eigen.eigenvalues();
                    b.principal = eigen.eigenvectors();
                    if (b.principal.determinant() < 0) b.principal.col(2) *= -1;
                }
                b.shapeMesh = m;
                // An open static mesh (terrain) is a sheet: sample it where it is.
                b.samples = sampleMeshSurface(m, spacing, problem.empty() ? b.inset : 0.0);
                for (Vec3d& p : b.samples) p = b.principal.transpose() * (p - b.com);
                // Triangle mesh for static collisions and the inside test at scene load.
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
                    hull.buildHull(margin);
                    auto convex = std::make_unique<btConvexHullShape>();
                    for (int k = 0; k < hull.numVertices(); ++k) convex->addPoint(hull.getVertexPointer()[k], false);
                    convex->recalcLocalAabb();
                    W.shapes.push_back(std::move(convex));
                }
                break;
            }
        }
        if (b.samples.empty()) throw MeshError(who + ": the body is too small to sample at particle radius " + std::to_string(r) + " m");
        shape = cachedShape ? cachedShape : W.shapes.back().get();
        // Boxes, cylinders and spheres hold their margin inside the dimensions (grown above); a hull or a
        // triangle mesh collides with its margin around it, so there the margin is the growth.
        if (spec.shape == BodyShape::Mesh)
            shape->setMargin(btScalar(std::max<double>(grow, 1e-4)));
        else
            shape->setMargin(std::min(shape->getMargin(), margin));

        if (b.moves()) {
            if (spec.motion != BodyMotion::Kinematic) {
                if ((spec.density > 0) == (spec.mass > 0))
                    throw MeshError(who + ": give either a density or a mass (exactly one) for a " + std::string(bodyMotionName(spec.motion)) + " body");
                b.mass = spec.mass > 0 ? spec.mass : spec.density * b.volume;
            }
        }
        // Shape-local samples for the overlap test.
        if (!cachedShape) {
            std::vector<Vec3d> shapeSamples;
            for (const Vec3d& p : b.samples) shapeSamples.push_back(b.principal * p + b.com);
            b.sampleHash = PointHash(spacing);
            for (const Vec3d& p : shapeSamples) b.sampleHash.insert(p);
        }

        // Pose at t = 0: principal frame → world.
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
            b.w = spec.motor.axis.normalized() * (spec.motor.rpm * 2 * M_PI / 60);
            const Vec3d pivot = spec.motor.pivotAtCentre ? b.c : spec.motor.pivot;
            b.v += b.w.cross(b.c - pivot);
        }
        if (dim == 2) b.v.z() = 0, b.w.x() = b.w.y() = 0;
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
            placeKinematic(b, 0.0);
            t.setBasis(btm(b.R));
            t.setOrigin(btv(b.c));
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
            if (spec.motion == BodyMotion::Motor) {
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
        }
        anyMoving_ |= b.moves();
        bodies_.push_back(std::move(b));
    }

    // Tank walls and wall blocks as static colliders; tank walls are slabs outside the inner faces.
    for (const TankWall& wall : settings_.walls) {
        const Vec3d lo = wall.box.min, hi = wall.box.max;
        const double thick = std::max(0.1 * (hi - lo).head(dim).maxCoeff(), 10 * r);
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
            blk = blk.expanded(grow);
            if (dim == 2) blk.min.z() = -1, blk.max.z() = 1;
            W.shapes.push_back(std::make_unique<btBoxShape>(btv(0.5 * (blk.max - blk.min))));
            btTransform t;
            t.setIdentity();
            t.setOrigin(btv(0.5 * (blk.max + blk.min)));
            W.add(W.shapes.back().get(), 0, btVector3(0, 0, 0), t, 0.5, 0, World::kFixed);
        }
    }
    force_.assign(bodies_.size(), Vec3d::Zero());
    moment_.assign(bodies_.size(), Vec3d::Zero());
    restartAverages();
    readStates();
}

RigidCoupling::~RigidCoupling() = default;

void RigidCoupling::restartAverages() {
    forceImpulse_.assign(bodies_.size(), Vec3d::Zero());
    torqueImpulse_.assign(bodies_.size(), Vec3d::Zero());
    motorImpulse_.assign(bodies_.size(), 0.0);
    averagedTime_ = 0;
}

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
                const Aabb box = b.shapeMesh.bounds();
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

void RigidCoupling::addBoundaryParticles(Simulation& sim) {
    std::vector<std::int32_t> bodyOf(sim.boundary().size(), BoundaryReactions::kNoBody);
    auto addBody = [&](std::size_t k) {
        Body& b = bodies_[k];
        std::vector<Vec3> x, v;
        for (const Vec3d& s : b.samples) {
            const Vec3d r = b.R * s;
            x.push_back((b.c + r).cast<Real>());
            v.push_back((b.v + b.w.cross(r)).cast<Real>());
        }
        b.first = sim.addBoundaryParticles(x, v, b.moves());
        bodyOf.resize(sim.boundary().size(), std::int32_t(k));
        states_[k].boundaryParticles = b.samples.size();
    };
    for (std::size_t k = 0; k < bodies_.size(); ++k)
        if (!bodies_[k].moves()) addBody(k);
    for (std::size_t k = 0; k < bodies_.size(); ++k)
        if (bodies_[k].moves()) addBody(k);
    sim.enableBoundaryReactions(std::move(bodyOf), int(bodies_.size()));
}

StageHook RigidCoupling::hooks() const {
    return StageHook::BeforeNeighborhood | StageHook::AfterPressure | StageHook::AfterStep;
}

void RigidCoupling::attach(Simulation& sim) {
    // Bodies fall with the fluid's gravity (set by the gravity effect, which the scene lists first).
    settings_.gravity = sim.gravity();
    world_->world.setGravity(btv(settings_.gravity));
    replaceSamples(sim);
}

void RigidCoupling::beforeNeighborhood(Simulation& sim) {
    BoundaryReactions* r = sim.boundaryReactions();
    if (!r) return;
    r->reset(sim.fluid().size());
    // How each body responds to the fluid's impulses this step, for the implicit pressure coupling.
    responses_.resize(bodies_.size());
    for (std::size_t k = 0; k < bodies_.size(); ++k) {
        const Body& b = bodies_[k];
        BodyResponse& out = responses_[k];
        out = BodyResponse{};
        out.centre = b.c;
        if (b.s.motion != BodyMotion::Dynamic && b.s.motion != BodyMotion::Motor) continue;
        const Eigen::Matrix3d inertiaWorld = b.R * (b.mass * b.inertia).asDiagonal() * b.R.transpose();
        if (b.s.motion == BodyMotion::Motor) {
            // The hinge holds the centre and every rotation but the one about its axis, and the motor holds
            // that one at its speed while the torque is below its limit: to the pressure solve the body is
            // velocity-driven (as kinematic). Giving it its free inertia about the axis then let the solve
            // expect the blades to yield, under-pressured them, and let water into them (measured: the
            // propeller jammed and turned backwards).
            // A motor at its torque limit does not hold its speed: it is a free rotor about the hinge, driven
            // by that torque. Solving it as velocity-driven then hands the fluid pressure impulses its inertia
            // cannot take (measured: a 1500 RPM paddle stalled by its start-up was spun back by the fluid in
            // one step, 24 % of E0 out of nothing). So after a step at the limit it responds about its axis,
            // and so it does in the first step: a rotor started at speed in fluid at rest would have to give
            // that fluid its momentum in one step, which no finite torque does.
            const double limit = b.s.motor.maxTorque;
            const bool atLimit = time_ == 0 || (limit > 0 && std::abs(states_[k].motorTorque) >= 0.999 * limit);
            if (!atLimit) continue;
            const Vec3d axis = states_[k].motorAxis;
            const Vec3d pivot = b.s.motor.pivotAtCentre ? b.c : b.s.motor.pivot;
            const Vec3d arm = (b.c - pivot) - (b.c - pivot).dot(axis) * axis;
            const double inertiaAxis = axis.dot(inertiaWorld * axis) + b.mass * arm.squaredNorm();
            out.centre = pivot;
            out.inverseInertia = axis * axis.transpose() / inertiaAxis;
            continue;
        } else if (settings_.dimension == 2) {
            out.inverseMass = 1 / b.mass;
            out.inverseInertia(2, 2) = 1 / inertiaWorld(2, 2);
        } else {
            out.inverseMass = 1 / b.mass;
            out.inverseInertia = inertiaWorld.inverse();
        }
    }
    r->setResponses(responses_);

    // Velocity-driven bodies (motors, kinematic paths) move their samples whatever the fluid does: the CFL
    // step must follow their fastest point (a blade tip). Dynamic bodies move with the fluid's forces and
    // enter through the fluid's speeds (including them cost a heavy disc's landing its stability: measured).
    double driven = 0;
    for (Body& b : bodies_) {
        if (b.s.motion != BodyMotion::Motor && b.s.motion != BodyMotion::Kinematic) continue;
        if (b.reach < 0) {  // the samples are fixed in the body: measured once, not every step
            b.reach = 0;
            for (const Vec3d& p : b.samples) b.reach = std::max(b.reach, p.norm());
        }
        driven = std::max(driven, b.v.norm() + b.w.norm() * b.reach);
    }
    sim.setDrivenBoundarySpeed(driven);
}

void RigidCoupling::afterPressure(Simulation& sim) {
    BoundaryReactions* reactions = sim.boundaryReactions();
    if (!reactions) return;
    sim.pressureSolver().addPressureReactions(sim, *reactions);
    std::fill(force_.begin(), force_.end(), Vec3d::Zero());
    std::fill(moment_.begin(), moment_.end(), Vec3d::Zero());
    reactions->accumulate(force_, moment_);
    // Torque about the centre of mass where the forces acted (before Bullet moves the body).
    for (std::size_t k = 0; k < bodies_.size(); ++k) moment_[k] -= bodies_[k].c.cross(force_[k]);
    // The bodies' work on the fluid this step: the fluid feels −F and −τ at the bodies' velocities.
    double work = 0;
    for (std::size_t k = 0; k < bodies_.size(); ++k)
        if (bodies_[k].moves()) work -= (force_[k].dot(bodies_[k].v) + moment_[k].dot(bodies_[k].w)) * sim.dt();
    sim.setBoundaryWork(work);
}

void RigidCoupling::afterStep(Simulation& sim) {
    const double dt = sim.dt();
    World& W = *world_;
    const int n = std::max(1, settings_.substeps);
    const double h = dt / n;
    // Forces and torques about the centre of mass at the start of the step; Bullet clears them after
    // every internal step, so they are applied before each sub-step.
    for (int sub = 0; sub < n; ++sub) {
        for (std::size_t k = 0; k < bodies_.size(); ++k) {
            Body& b = bodies_[k];
            if (b.s.motion == BodyMotion::Dynamic || b.s.motion == BodyMotion::Motor) {
                b.rigid->applyCentralForce(btv(force_[k]));
                b.rigid->applyTorque(btv(moment_[k]));
            }
            if (b.hinge) b.hinge->enableAngularMotor(true, btScalar(b.s.motor.rpm * 2 * M_PI / 60), btScalar(b.s.motor.maxTorque * h));
            if (b.s.motion == BodyMotion::Kinematic) {
                // Prescribed motion, set at the end of the sub-step; Bullet derives the kinematic body's
                // contact velocity from the motion-state change.
                placeKinematic(b, time_ + (sub + 1) * h);
                btTransform tr;
                tr.setBasis(btm(b.R));
                tr.setOrigin(btv(b.c));
                b.rigid->getMotionState()->setWorldTransform(tr);
            }
        }
        W.world.stepSimulation(btScalar(h), 0, btScalar(h));
        W.world.clearForces();
    }
    // Contacts at the poses the step ended with (Bullet's own pass ran at the poses it started from): the
    // contact state then depends on the current poses only, as it does after restoreState's pass, so a
    // resumed run continues bit-identically.
    W.world.performDiscreteCollisionDetection();
    time_ += dt;
    readStates();
    for (std::size_t k = 0; k < bodies_.size(); ++k) {
        forceImpulse_[k] += force_[k] * dt;
        torqueImpulse_[k] += moment_[k] * dt;
        motorImpulse_[k] += states_[k].motorTorque * dt;
    }
    averagedTime_ += dt;
    for (std::size_t k = 0; k < bodies_.size(); ++k) {
        states_[k].meanFluidForce = forceImpulse_[k] / averagedTime_;
        states_[k].meanFluidTorque = torqueImpulse_[k] / averagedTime_;
        states_[k].meanMotorTorque = motorImpulse_[k] / averagedTime_;
    }
    replaceSamples(sim);
}

void RigidCoupling::placeKinematic(Body& b, double t) const {
    // R(t) = exp([ω] t) R0; the shape's origin follows c0 + v t or the keyframed path.
    const double angle = b.s.angularVelocity.norm() * t;
    b.R = angle > 0 ? Eigen::Matrix3d(Eigen::AngleAxisd(angle, b.s.angularVelocity.normalized()).toRotationMatrix() * b.R0)
                    : b.R0;
    const Eigen::Matrix3d shapeR = b.R * b.principal.transpose();
    Vec3d origin = b.s.position + b.s.linearVelocity * t, originVelocity = b.s.linearVelocity;
    const auto& path = b.s.path;
    if (!path.empty()) {
        originVelocity.setZero();
        if (t <= path.front().first) origin = path.front().second;
        else if (t >= path.back().first) origin = path.back().second;
        else
            for (std::size_t k = 1; k < path.size(); ++k)
                if (t < path[k].first) {
                    const double span = path[k].first - path[k - 1].first;
                    originVelocity = (path[k].second - path[k - 1].second) / span;
                    origin = path[k - 1].second + originVelocity * (t - path[k - 1].first);
                    break;
                }
    }
    b.c = origin + shapeR * b.com;
    b.v = originVelocity + b.s.angularVelocity.cross(b.c - origin);
    b.w = b.s.angularVelocity;
    if (settings_.dimension == 2) b.v.z() = 0, b.c.z() = 0;
}

void RigidCoupling::readStates() {
    states_.resize(bodies_.size());
    for (std::size_t k = 0; k < bodies_.size(); ++k) {
        Body& b = bodies_[k];
        if (b.s.motion == BodyMotion::Dynamic || b.s.motion == BodyMotion::Motor) {
            const btTransform& t = b.rigid->getCenterOfMassTransform();
            b.R = eig(t.getBasis());
            b.c = eig(t.getOrigin());
            b.v = eig(b.rigid->getLinearVelocity());
            b.w = eig(b.rigid->getAngularVelocity());
        }
        BodyState& s = states_[k];
        s.name = b.s.name;
        s.motion = b.s.motion;
        s.mass = b.mass;
        s.volume = b.volume;
        s.centreOfMass = b.c;
        const Eigen::Matrix3d shapeR = b.R * b.principal.transpose();
        s.orientation = Eigen::Quaterniond(shapeR).normalized();
        s.origin = b.c - shapeR * b.com;
        s.linearVelocity = b.v;
        s.angularVelocity = b.w;
        s.fluidForce = force_[k];
        s.fluidTorque = moment_[k];
        if (b.hinge) {
            const Vec3d axis = b.R * eig(b.hinge->getFrameOffsetA().getBasis().getColumn(2));
            s.motorTorque = eig(b.feedback->m_appliedTorqueBodyA).dot(axis);
            s.motorAxis = axis.normalized();
        }
    }
}

void RigidCoupling::replaceSamples(Simulation& sim) {
    if (!anyMoving_) return;
    Vec3* x = sim.boundary().get<Vec3>("x").data();
    Vec3* v = sim.boundary().get<Vec3>("v").data();
    Vec3* w = sim.boundary().has("omega") ? sim.boundary().get<Vec3>("omega").data() : nullptr;
    for (Body& b : bodies_) {
        if (!b.moves()) continue;
        const Eigen::Matrix<Real, 3, 3> R = b.R.cast<Real>();
        const Vec3 c = b.c.cast<Real>(), vc = b.v.cast<Real>(), wc = b.w.cast<Real>();
        const std::size_t first = b.first;
        forEachParticle(b.samples.size(), [&](std::size_t k) {
            const Vec3 r = R * b.samples[k].cast<Real>();
            x[first + k] = c + r;
            v[first + k] = vc + wc.cross(r);
            if (w) w[first + k] = wc;
        });
    }
    sim.boundaryMoved();
}

namespace {

void pushVector(std::vector<double>& out, const btVector3& v) {
    for (int a = 0; a < 3; ++a) out.push_back(double(v[a]));
}
void pushTransform(std::vector<double>& out, const btTransform& t) {
    for (int r = 0; r < 3; ++r) pushVector(out, t.getBasis()[r]);
    pushVector(out, t.getOrigin());
}
void pushVector(std::vector<double>& out, const Vec3d& v) { out.insert(out.end(), v.data(), v.data() + 3); }
// Every field of a cached contact point but the user pointer (null here: no contact callbacks).
void pushContactPoint(std::vector<double>& out, const btManifoldPoint& p) {
    for (const btVector3* v : {&p.m_localPointA, &p.m_localPointB, &p.m_positionWorldOnB, &p.m_positionWorldOnA,
                               &p.m_normalWorldOnB, &p.m_lateralFrictionDir1, &p.m_lateralFrictionDir2})
        pushVector(out, *v);
    for (btScalar x : {p.m_distance1, p.m_combinedFriction, p.m_combinedRollingFriction, p.m_combinedSpinningFriction,
                       p.m_combinedRestitution, p.m_appliedImpulse, p.m_prevRHS, p.m_appliedImpulseLateral1,
                       p.m_appliedImpulseLateral2, p.m_contactMotion1, p.m_contactMotion2, p.m_contactCFM, p.m_contactERP,
                       p.m_frictionCFM})
        out.push_back(double(x));
    for (int i : {p.m_partId0, p.m_partId1, p.m_index0, p.m_index1, p.m_contactPointFlags, p.m_lifeTime}) out.push_back(double(i));
}

// Reads back what the push functions wrote, in order; throws when the list runs out.
struct StateReader {
    const std::vector<double>& s;
    std::size_t at = 0;
    double next() {
        if (at >= s.size()) throw std::invalid_argument("rigid bodies: saved state is shorter than this scene needs");
        return s[at++];
    }
    btVector3 btVector() {
        const double x = next(), y = next(), z = next();
        return btVector3(btScalar(x), btScalar(y), btScalar(z));
    }
    btManifoldPoint contactPoint() {
        btManifoldPoint p;
        for (btVector3* v : {&p.m_localPointA, &p.m_localPointB, &p.m_positionWorldOnB, &p.m_positionWorldOnA,
                             &p.m_normalWorldOnB, &p.m_lateralFrictionDir1, &p.m_lateralFrictionDir2})
            *v = btVector();
        for (btScalar* x : {&p.m_distance1, &p.m_combinedFriction, &p.m_combinedRollingFriction, &p.m_combinedSpinningFriction,
                            &p.m_combinedRestitution, &p.m_appliedImpulse, &p.m_prevRHS, &p.m_appliedImpulseLateral1,
                            &p.m_appliedImpulseLateral2, &p.m_contactMotion1, &p.m_contactMotion2, &p.m_contactCFM,
                            &p.m_contactERP, &p.m_frictionCFM})
            *x = btScalar(next());
        for (int* i : {&p.m_partId0, &p.m_partId1, &p.m_index0, &p.m_index1, &p.m_contactPointFlags, &p.m_lifeTime})
            *i = int(next());
        p.m_userPersistentData = nullptr;
        return p;
    }
    btTransform transform() {
        btMatrix3x3 m;
        for (int r = 0; r < 3; ++r) m[r] = btVector();
        return btTransform(m, btVector());
    }
    Vec3d vector() {
        const double x = next(), y = next(), z = next();
        return Vec3d(x, y, z);
    }
};

}  // namespace

std::vector<double> RigidCoupling::saveState() const {
    std::vector<double> out{time_, averagedTime_, double(bodies_.size())};
    for (std::size_t k = 0; k < bodies_.size(); ++k) {
        const Body& b = bodies_[k];
        pushVector(out, force_[k]);
        pushVector(out, moment_[k]);
        pushVector(out, forceImpulse_[k]);
        pushVector(out, torqueImpulse_[k]);
        out.push_back(motorImpulse_[k]);
        pushVector(out, states_[k].meanFluidForce);
        pushVector(out, states_[k].meanFluidTorque);
        out.push_back(states_[k].meanMotorTorque);
        if (!b.moves()) continue;
        out.insert(out.end(), b.R.data(), b.R.data() + 9);
        pushVector(out, b.c);
        pushVector(out, b.v);
        pushVector(out, b.w);
        const btRigidBody& r = *b.rigid;
        pushTransform(out, r.getWorldTransform());
        pushTransform(out, r.getInterpolationWorldTransform());
        pushVector(out, r.getLinearVelocity());
        pushVector(out, r.getAngularVelocity());
        pushVector(out, r.getInterpolationLinearVelocity());
        pushVector(out, r.getInterpolationAngularVelocity());
        btTransform motion;
        r.getMotionState()->getWorldTransform(motion);
        pushTransform(out, motion);
        if (b.feedback) {
            pushVector(out, b.feedback->m_appliedForceBodyA);
            pushVector(out, b.feedback->m_appliedTorqueBodyA);
            pushVector(out, b.feedback->m_appliedForceBodyB);
            pushVector(out, b.feedback->m_appliedTorqueBodyB);
        }
    }
    // Bullet's contact manifolds: which pairs touch, and every cached point with its warm-start impulses and
    // lifetime, field by field.
    btDispatcher& d = *const_cast<btDiscreteDynamicsWorld&>(world_->world).getDispatcher();  // its getters are not const
    out.push_back(double(d.getNumManifolds()));
    for (int m = 0; m < d.getNumManifolds(); ++m) {
        const btPersistentManifold& pm = *d.getManifoldByIndexInternal(m);
        out.push_back(double(pm.getBody0()->getWorldArrayIndex()));
        out.push_back(double(pm.getBody1()->getWorldArrayIndex()));
        out.push_back(double(pm.getNumContacts()));
        for (int c = 0; c < pm.getNumContacts(); ++c) pushContactPoint(out, pm.getContactPoint(c));
    }
    return out;
}

// The contact manifolds as saved. A collision pass at the restored poses creates the broadphase pairs, the
// collision algorithms and their (fresh) manifolds; each then takes the saved manifold of its body pair, and
// the dispatcher's manifold list is put back in the saved order (the order the constraint solver visits
// contacts in). Manifolds the saved run did not have are emptied: the next step's collision pass fills them
// as it would have.
static void restoreManifolds(btDiscreteDynamicsWorld& world, StateReader& in) {
    const std::size_t count = std::size_t(in.next());
    world.performDiscreteCollisionDetection();
    btDispatcher& d = *world.getDispatcher();
    btPersistentManifold** list = d.getInternalManifoldPointer();
    const int live = d.getNumManifolds();
    for (int m = 0; m < live; ++m) list[m]->clearManifold();
    int placed = 0;
    for (std::size_t k = 0; k < count; ++k) {
        const int body0 = int(in.next()), body1 = int(in.next()), points = int(in.next());
        if (points < 0 || points > MANIFOLD_CACHE_SIZE) throw std::invalid_argument("rigid bodies: corrupt saved contacts");
        btManifoldPoint saved[MANIFOLD_CACHE_SIZE];
        for (int c = 0; c < points; ++c) saved[c] = in.contactPoint();
        for (int m = placed; m < live; ++m) {
            btPersistentManifold* pm = list[m];
            if (pm->getBody0()->getWorldArrayIndex() != body0 || pm->getBody1()->getWorldArrayIndex() != body1) continue;
            pm->setNumContacts(points);
            for (int c = 0; c < points; ++c) pm->getContactPoint(c) = saved[c];
            std::swap(list[placed], list[m]);
            list[placed]->m_index1a = placed;
            list[m]->m_index1a = m;
            ++placed;
            break;
        }
    }
}

void RigidCoupling::restoreState(const std::vector<double>& state) {
    StateReader in{state};
    time_ = in.next();
    averagedTime_ = in.next();
    if (std::size_t(in.next()) != bodies_.size())
        throw std::invalid_argument("rigid bodies: saved state has another number of bodies");
    std::vector<BodyState> means(bodies_.size());
    for (std::size_t k = 0; k < bodies_.size(); ++k) {
        Body& b = bodies_[k];
        force_[k] = in.vector();
        moment_[k] = in.vector();
        forceImpulse_[k] = in.vector();
        torqueImpulse_[k] = in.vector();
        motorImpulse_[k] = in.next();
        means[k].meanFluidForce = in.vector();
        means[k].meanFluidTorque = in.vector();
        means[k].meanMotorTorque = in.next();
        if (!b.moves()) continue;
        for (int i = 0; i < 9; ++i) b.R.data()[i] = in.next();
        b.c = in.vector();
        b.v = in.vector();
        b.w = in.vector();
        btRigidBody& r = *b.rigid;
        // setCenterOfMassTransform would also reset the interpolation state; set each part as saved.
        r.setWorldTransform(in.transform());
        r.setInterpolationWorldTransform(in.transform());
        r.setLinearVelocity(in.btVector());
        r.setAngularVelocity(in.btVector());
        r.setInterpolationLinearVelocity(in.btVector());
        r.setInterpolationAngularVelocity(in.btVector());
        r.getMotionState()->setWorldTransform(in.transform());
        r.updateInertiaTensor();  // I⁻¹ in world axes, from the restored basis (as Bullet does after a step)
        if (b.feedback) {
            b.feedback->m_appliedForceBodyA = in.btVector();
            b.feedback->m_appliedTorqueBodyA = in.btVector();
            b.feedback->m_appliedForceBodyB = in.btVector();
            b.feedback->m_appliedTorqueBodyB = in.btVector();
        }
    }
    restoreManifolds(world_->world, in);
    if (in.at != state.size()) throw std::invalid_argument("rigid bodies: saved state is longer than this scene needs");
    readStates();
    for (std::size_t k = 0; k < bodies_.size(); ++k) {
        states_[k].meanFluidForce = means[k].meanFluidForce;
        states_[k].meanFluidTorque = means[k].meanFluidTorque;
        states_[k].meanMotorTorque = means[k].meanMotorTorque;
    }
}

TriangleMesh RigidCoupling::worldMesh(std::size_t body) const {
    const Body& b = bodies_[body];
    TriangleMesh m = b.shapeMesh;
    const Eigen::Matrix3d shapeR = b.R * b.principal.transpose();
    const Vec3d origin = b.c - shapeR * b.com;
    m.transform(1.0, shapeR, origin);
    return m;
}

double RigidCoupling::motorSpeed(std::size_t body) const {
    const Body& b = bodies_[body];
    return b.s.motion == BodyMotion::Motor ? b.s.motor.rpm * 2 * M_PI / 60 : 0.0;
}

std::size_t RigidCoupling::movingSampleCount() const {
    std::size_t n = 0;
    for (const Body& b : bodies_)
        if (b.moves()) n += b.samples.size();
    return n;
}

}  // namespace swirl
