// The coupling in a step, in the order of rigid_coupling.h's design note: the bodies' responses for the
// pressure solve; the fluid's force and torque on each body, F = Σ_b F_b and τ = Σ_b (x_b − c) × F_b over its
// samples b, each F_b the opposite of what sample b did to the fluid (Akinci et al. 2012, two-way coupling);
// the Bullet step; the samples re-placed where Bullet has the bodies. And the body states the outputs read.
#include "coupling/rigid_coupling_internal.h"

#include "fluid/simulation.h"

#include <cmath>
#include <stdexcept>

namespace swirl {

void RigidCoupling::restartAverages() {
    forceImpulse_.assign(bodies_.size(), Vec3d::Zero());
    torqueImpulse_.assign(bodies_.size(), Vec3d::Zero());
    motorImpulse_.assign(bodies_.size(), 0.0);
    averagedTime_ = 0;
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
    // Bullet has the bodies fall with settings_.gravity (set in the constructor); it must be the fluid's. The
    // buoyancy −ρ0 V g comes from the fluid's pressure and the weight m g from Bullet: they balance at the
    // density Archimedes predicts only with one g. The gravity effect sets the fluid's in its attach, which
    // runs before this one (the coupling is added after every other effect).
    if (sim.gravity() != settings_.gravity)
        throw std::logic_error("rigid bodies: the bodies' gravity (RigidWorldSettings::gravity) differs from the fluid's");
    replaceSamples(sim);
}

void RigidCoupling::beforeNeighborhood(Simulation& sim) {
    BoundaryReactions* r = sim.boundaryReactions();
    if (!r) return;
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
    // On several processes each holds the reactions of its own fluid particles: the totals are summed in rank
    // order, so every process hands Bullet the same bits and the bodies move identically everywhere.
    sim.sumOverProcesses(force_, moment_, reduced_);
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
            if (b.hinge) b.hinge->enableAngularMotor(true, btScalar(b.s.motor.angularSpeed()), btScalar(b.s.motor.maxTorque * h));
            if (b.s.motion == BodyMotion::Kinematic) {
                // Prescribed motion, set at the end of the sub-step; Bullet derives the kinematic body's
                // contact velocity from the motion-state change.
                rigid_internal::placeKinematic(b, time_ + (sub + 1) * h, settings_.dimension);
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

void rigid_internal::placeKinematic(Body& b, double t, int dimension) {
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
    if (dimension == 2) b.v.z() = 0, b.c.z() = 0;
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
    return b.s.motion == BodyMotion::Motor ? b.s.motor.angularSpeed() : 0.0;
}

std::size_t RigidCoupling::movingSampleCount() const {
    std::size_t n = 0;
    for (const Body& b : bodies_)
        if (b.moves()) n += b.samples.size();
    return n;
}

}  // namespace swirl
