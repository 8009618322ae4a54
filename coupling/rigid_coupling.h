// Rigid bodies in the fluid: Bullet dynamics and Akinci et al. 2012 two-way coupling.
//
// Design note. Each body is sampled once, in its own principal frame (centre of mass at the origin,
// axes along the principal moments), into boundary particles that lie inset inside its surface
// (surface_sampling.h). Bullet owns the motion; this effect owns the exchange, in this order per step:
//   1. before the neighbor search: the per-body force sinks are cleared (Simulation::step, once the particles
//      stepped are known);
//   2. the fluid step runs; every fluid–boundary pair term that the effects evaluate for a body particle
//      is recorded with its opposite sign (fluid/boundary_reactions.h), and after the density solve the
//      pressure impulses of both DFSPH solves are added (DfsphSolver::addPressureReactions). The force on
//      a body is therefore exactly minus what its particles did to the fluid in this step;
//   3. after the fluid positions advance: force and torque (about the centre of mass) go to Bullet,
//      Bullet advances by the same Δt (optionally in sub-steps), and the samples are re-placed at
//      x = c + R s, v = v_c + Ω × (x − c), so the next search sees the bodies where Bullet put them;
//      ψ is recomputed for the moving samples and the walls near them.
// The fluid is explicit in the body's state, as in Akinci et al.: light bodies (≲ 0.3 ρ) with a large
// added mass can need sub-steps or a smaller CFL factor.
//
// Collision shapes (body–body and body–tank contact only; the fluid sees the samples): primitives as
// Bullet primitives; static meshes as BVH triangle meshes (exact, concave); moving meshes as convex
// hulls (simplified by btShapeHull). GImpact would keep concavity for moving meshes but is slower and
// far less robust in contact; propellers and floating bodies rarely touch anything but the fluid.
//
// 2D scenes: bodies are extruded 1 m in z (mass and inertia per unit depth, like the fluid), move in the
// xy plane and rotate about z only; shapes are box and sphere (a disc).
#pragma once

#include "coupling/mesh.h"
#include "fluid/boundary_reactions.h"
#include "fluid/effect.h"
#include "fluid/types.h"

#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace swirl {

class Simulation;
namespace rigid_internal {
struct Body;
struct World;
}  // namespace rigid_internal

// Plane: a finite sheet in the shape's local xz plane (2D: a segment along x), size from halfExtents x
// and z; it has no volume, so it is static or kinematic, and its samples lie on it.
enum class BodyShape { Box, Sphere, Cylinder, Plane, Mesh };
enum class BodyMotion {
    Static,     // fixed; the fluid's force on it is still measured
    Dynamic,    // moved by Bullet under gravity, fluid forces and contacts
    Kinematic,  // prescribed constant linear and angular velocity; pushes fluid and bodies, feels nothing
    Motor,      // dynamic, on a hinge to the world, driven towards a target angular speed
};

// "static", "dynamic", "kinematic", "motor": as in scenes and bodies.csv.
const char* bodyMotionName(BodyMotion m);

struct MotorSettings {
    Vec3d axis{0, 1, 0};         // hinge axis in world coordinates at t = 0 (normalised)
    double rpm = 150;            // target angular speed about the axis, 1/min (right-handed)
    double angularSpeed() const { return rpm * 2 * M_PI / 60; }  // the target speed in rad/s
    double maxTorque = 100;      // most torque the motor applies, N m
    bool pivotAtCentre = true;   // hinge through the centre of mass
    Vec3d pivot{0, 0, 0};        // else this world point, m
};

struct RigidBodySettings {
    std::string name;
    BodyShape shape = BodyShape::Box;
    Vec3d halfExtents{0.1, 0.1, 0.1};  // box, m
    double radius = 0.1;                // sphere, cylinder, m
    double halfHeight = 0.1;            // cylinder, along its local y, m
    std::string meshFile;               // mesh
    double scale = 1;                   // mesh file units → m
    Vec3d position{0, 0, 0};            // where the shape's local origin is placed, m
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    BodyMotion motion = BodyMotion::Static;
    double density = 0;                 // kg/m³ (or set mass)
    double mass = 0;                    // kg (kg per metre of depth in 2D)
    double friction = 0.5;              // Coulomb coefficient in Bullet contacts
    double restitution = 0;
    Vec3d linearVelocity{0, 0, 0};      // m/s: initial (dynamic), constant (kinematic)
    Vec3d angularVelocity{0, 0, 0};     // rad/s, world frame
    // Kinematic: keyframes (time s, position of the shape's origin m), linearly interpolated and held at
    // the ends; replaces `linearVelocity` when given. Times must increase.
    std::vector<std::pair<double, Vec3d>> path;
    MotorSettings motor;
    double surfaceInset = -1;           // m; < 0: the calibrated Akinci offset (1.2 r; 1.22 r in 2D)
};

// A body the coupling refuses. what() reads "body 'NAME': problem"; the fields say which body and, for a
// value validateBodySettings rejects, which setting, so that a front end can point at its own input.
class BodyError : public MeshError {
public:
    enum class Setting {
        None,    // the settings are valid, but the body cannot be built from them (its mesh file, or too
                 // small to sample at the particle radius)
        Shape,   // shape
        Size,    // halfExtents (box edges, plane size)
        Motion,  // motion
        Mass,    // density and mass
    };
    BodyError(std::size_t body, const std::string& name, Setting setting, const std::string& problem,
              const std::string& logPrefix = "");
    std::size_t body;     // index in the list given to RigidCoupling
    Setting setting;
    std::string problem;  // what is wrong, without the body's name
};

// What the coupling needs of one body's settings, checked before anything is built (RigidCoupling checks
// every body first): a shape the dimension has, a positive box or plane size, a plane that is static or
// kinematic, exactly one of density and mass for a dynamic or motor body. Throws BodyError naming `index`.
void validateBodySettings(const RigidBodySettings& body, int dimension, std::size_t index, const std::string& logPrefix = "");

struct TankWall {
    Aabb box;              // m
    bool inside = true;    // true: a tank (collide with its inner faces); false: a solid block
    bool openTop = false;
};

struct RigidWorldSettings {
    int dimension = 3;
    double particleRadius = 0.025;  // fluid r, m: sampling spacing 2r
    double restDensity = 1000;      // kg/m³, for the mass of bodies given by density ratio
    Vec3d gravity{0, -9.81, 0};     // m/s², the bodies'; must be the fluid's (attach checks)
    std::vector<TankWall> walls;    // static scene walls, as Bullet colliders
    int substeps = 1;               // Bullet steps per fluid step
    // Bullet's contact takes over when this much gap is left between two surfaces (a body and a wall or
    // another body), m; < 0: one particle diameter 2r. The fluid cannot resolve a film thinner than a
    // particle: a body driven into one squeezes its particles through the boundary layers and blows them out
    // (tests/stress: a 10 ρ0 disc landing at 2.8 m/s gained 17 % energy). Every collider is inflated by half.
    double contactGap = -1;
};

// One body's state after the last step.
struct BodyState {
    std::string name;
    BodyMotion motion = BodyMotion::Static;
    double mass = 0, volume = 0;             // kg, m³ (per metre of depth in 2D)
    Vec3d centreOfMass{0, 0, 0};             // m
    Eigen::Quaterniond orientation{1, 0, 0, 0};  // of the shape's local frame (as given in the scene)
    Vec3d origin{0, 0, 0};                   // the shape's local origin, m
    Vec3d linearVelocity{0, 0, 0};           // m/s
    Vec3d angularVelocity{0, 0, 0};          // rad/s
    Vec3d fluidForce{0, 0, 0};               // N, over the last step
    Vec3d fluidTorque{0, 0, 0};              // N m about the centre of mass
    Vec3d meanFluidForce{0, 0, 0};           // N, time average since the last restartAverages()
    Vec3d meanFluidTorque{0, 0, 0};          // N m
    double motorTorque = 0;                  // N m about the motor axis (motor bodies), last step
    Vec3d motorAxis{0, 0, 0};                // the hinge axis in world coordinates (motor bodies), unit
    double meanMotorTorque = 0;              // N m, time average
    std::size_t boundaryParticles = 0;
};

class RigidCoupling : public Effect {
public:
    // Checks every body's settings (validateBodySettings), loads meshes, computes mass properties and
    // samples; throws BodyError.
    RigidCoupling(RigidWorldSettings world, std::vector<RigidBodySettings> bodies, std::string logPrefix = "");
    ~RigidCoupling() override;

    // Whether a point (m) lies inside a body at t = 0 or within `margin` (m) of its surface.
    bool overlapsBody(const Vec3d& p, double margin) const;
    // Adds every body's samples to the simulation (static bodies first, then moving ones) and enables
    // the force sinks. Call after the static walls, before Simulation::initialize.
    void addBoundaryParticles(Simulation& sim);

    std::string name() const override { return "rigid bodies"; }
    StageHook hooks() const override;
    void attach(Simulation& sim) override;
    void beforeNeighborhood(Simulation& sim) override;
    void afterPressure(Simulation& sim) override;
    void afterStep(Simulation& sim) override;
    // Checkpoints: the coupling's clock and force averages, and per moving body its pose and velocities as
    // Bullet holds them (world and interpolation transforms and velocities, the motion state, the hinge's
    // feedback), and Bullet's contact manifolds with their warm-start impulses (docs/checkpoints.md).
    std::vector<double> saveState() const override;
    void restoreState(const std::vector<double>& state) override;

    const std::vector<BodyState>& states() const { return states_; }
    // A motor's target angular speed, rad/s (0 for other bodies).
    double motorSpeed(std::size_t body) const;
    // Starts new time averages of the fluid force, torque and motor torque (per frame, or after settling).
    void restartAverages();
    // A body's surface in world coordinates now (for exporters and previews).
    TriangleMesh worldMesh(std::size_t body) const;
    // Sample count of the moving bodies, for benchmarks.
    std::size_t movingSampleCount() const;

    // Re-places the moving bodies' samples where Bullet has them, x = c + R s, v = v_c + Ω × r, and marks the
    // boundary moved (afterStep does this after the Bullet step). Public for benchmarks.
    void replaceSamples(Simulation& sim);

private:
    using Body = rigid_internal::Body;    // coupling/rigid_coupling_internal.h
    using World = rigid_internal::World;
    void readStates();

    RigidWorldSettings settings_;
    std::vector<Body> bodies_;
    std::unique_ptr<World> world_;
    std::vector<BodyState> states_;
    std::vector<Vec3d> force_, moment_;  // per body, this step (reused); moment_ ends as torque about c
    std::vector<double> reduced_;        // force_ and moment_ packed for the sum over processes
    std::vector<Vec3d> forceImpulse_, torqueImpulse_;  // ∫ F dt, ∫ τ dt since restartAverages()
    std::vector<double> motorImpulse_;
    std::vector<BodyResponse> responses_;
    double averagedTime_ = 0;
    bool anyMoving_ = false;
    double time_ = 0;
};

}  // namespace swirl
