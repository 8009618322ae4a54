// Private to coupling/: what RigidCoupling keeps per body and of the Bullet world, shared by its three
// source files:
//   rigid_bodies.cpp    settings checks, the shape builders (geometry, mass properties, samples, colliders),
//                       the pose at t = 0, motors, tank walls as colliders, and the overlap test at scene load;
//   rigid_coupling.cpp  the coupling hooks of a step (Akinci et al. 2012 two-way exchange) and the body states;
//   rigid_state.cpp     checkpoints: the coupling's clock and averages, Bullet's bodies and contact manifolds.
// Not installed and not included outside coupling/ (the app sees rigid_coupling.h only).
#pragma once

#include "coupling/rigid_coupling.h"
#include "coupling/surface_sampling.h"

#include <btBulletDynamicsCommon.h>

#include <memory>
#include <vector>

namespace swirl {

// Bullet ↔ Eigen. btScalar may be float: the conversion to Bullet rounds, the way back is exact.
inline btVector3 btv(const Vec3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }
inline Vec3d eig(const btVector3& v) { return Vec3d(v.x(), v.y(), v.z()); }
inline btMatrix3x3 btm(const Eigen::Matrix3d& m) {
    return btMatrix3x3(btScalar(m(0, 0)), btScalar(m(0, 1)), btScalar(m(0, 2)), btScalar(m(1, 0)), btScalar(m(1, 1)),
                       btScalar(m(1, 2)), btScalar(m(2, 0)), btScalar(m(2, 1)), btScalar(m(2, 2)));
}
inline Eigen::Matrix3d eig(const btMatrix3x3& m) {
    Eigen::Matrix3d r;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r(i, j) = m[i][j];
    return r;
}

namespace rigid_internal {

struct Body {
    RigidBodySettings s;
    TriangleMesh shapeMesh;                                   // shape-local frame, m (for output)
    Aabb shapeBounds;                                         // of shapeMesh (the inside test asks it per point)
    Eigen::Matrix3d principal = Eigen::Matrix3d::Identity();  // principal frame → shape-local
    Vec3d com{0, 0, 0};                                       // centre of mass in shape-local coordinates
    double volume = 0, mass = 0;
    Vec3d inertia{0, 0, 0};                                   // principal moments per unit mass, m² (× mass: kg m²)
    std::vector<Vec3d> samples;                               // principal frame, m
    double reach = -1;  // m, the farthest sample from the centre of mass (velocity-driven bodies; set on first use)
    PointHash sampleHash;                                     // the samples in the shape-local frame (overlap test)
    double inset = 0;                                         // m, how far the samples lie inside the surface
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

struct World {
    btDefaultCollisionConfiguration configuration;
    btCollisionDispatcher dispatcher{&configuration};
    // Brute-force pairs (a scene has tens of colliders): which pairs exist then depends on the poses alone.
    // The tree broadphase keeps a pair set that depends on when each body last left its fattened box, so a
    // run resumed from a checkpoint would find pairs the uninterrupted run had not (measured: an empty
    // manifold more, once the contact gap grew the colliders).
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

// A kinematic body's pose and velocities at time t (s): R(t) = exp([ω] t) R0, the shape's origin on its
// straight line or keyframed path (rigid_coupling.cpp).
void placeKinematic(Body& b, double t, int dimension);

}  // namespace rigid_internal
}  // namespace swirl
