#include "app/scene/speed_scale.h"

#include "coupling/rigid_coupling.h"
#include "fluid/effects/emitter.h"

#include <algorithm>
#include <cmath>

namespace swirl {

double freeFallSpeed(const Simulation& sim) {
    const Vec3d g = sim.gravity();
    if (!(g.norm() > 0)) return 0;
    // Height of the domain along g: the largest drop a particle inside it can make.
    const Aabb& dom = sim.settings().domain;
    const Vec3d down = g.normalized();
    double height = 0;
    for (int d = 0; d < 3; ++d) height += std::abs(down[d]) * (dom.max[d] - dom.min[d]);
    return std::sqrt(2 * g.norm() * height);
}

double sceneInitialSpeed(const Simulation& sim, const RigidCoupling* rigid) {
    double speed = 1.0;
    for (const ParticleStore* store : {&sim.fluid(), &sim.boundary()}) {
        const auto& v = store->get<Vec3>("v");
        for (std::size_t i = 0; i < v.size(); ++i) speed = std::max(speed, double(v[i].norm()));
    }
    for (const auto& e : sim.effects())
        if (const auto* em = dynamic_cast<const Emitter*>(e.get())) speed = std::max(speed, em->settings().speed);
    if (rigid)
        for (std::size_t k = 0; k < rigid->states().size(); ++k) {
            const BodyState& b = rigid->states()[k];
            double reach = 0;
            for (const Vec3d& p : rigid->worldMesh(k).vertices) reach = std::max(reach, (p - b.centreOfMass).norm());
            const double omega = b.motion == BodyMotion::Motor ? std::abs(rigid->motorSpeed(k)) : b.angularVelocity.norm();
            speed = std::max(speed, b.linearVelocity.norm() + omega * reach);
        }
    return speed;
}

double sceneSpeedScale(const Simulation& sim, const RigidCoupling* rigid) {
    return std::max(sceneInitialSpeed(sim, rigid), freeFallSpeed(sim));
}

}  // namespace swirl
