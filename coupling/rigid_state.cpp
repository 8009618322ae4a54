// Checkpoints of the rigid coupling (docs/checkpoints.md): the coupling's clock and force averages, per
// moving body the pose and velocities as Bullet holds them, and Bullet's contact manifolds with their
// warm-start impulses, so that a resumed run continues bit for bit.
#include "coupling/rigid_coupling_internal.h"

#include <stdexcept>
#include <utility>

namespace swirl {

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

}  // namespace swirl
