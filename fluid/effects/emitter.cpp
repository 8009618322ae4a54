#include "fluid/effects/emitter.h"

#include "fluid/simulation.h"

#include <stdexcept>
#include <string>

#include <cmath>

namespace swirl {

void Emitter::attach(Simulation& sim) {
    spacing_ = sim.settings().spacing();
    const Vec3d n = s_.direction.normalized();
    // In-plane axes: a ⟂ n in the xy plane (the only one in 2D), b = n × a.
    Vec3d a = Vec3d(-n.y(), n.x(), 0);
    if (a.norm() < 1e-9) a = Vec3d::UnitX();
    a.normalize();
    const Vec3d b = n.cross(a);
    axisA_ = a;
    axisB_ = b;
    const int na = std::max(1, int(std::floor(2 * s_.halfExtents.x() / spacing_ + 1e-9)));
    const int nb = sim.dimension() == 3 ? std::max(1, int(std::floor(2 * s_.halfExtents.y() / spacing_ + 1e-9))) : 1;
    for (int i = 0; i < na; ++i)
        for (int j = 0; j < nb; ++j) {
            const double u = (i + 0.5) * spacing_ - 0.5 * na * spacing_;
            const double w = sim.dimension() == 3 ? (j + 0.5) * spacing_ - 0.5 * nb * spacing_ : 0.0;
            layer_.push_back(u * a + w * b);
        }
    x_.resize(layer_.size());
    v_.resize(layer_.size());
    // A new layer enters at once.
    travelled_ = spacing_;
    if (reserveUntil_ < 1e299 && s_.speed > 0) {
        const double duration = std::min(reserveUntil_, s_.endTime) - s_.startTime;
        const double layers = std::max(0.0, duration) * s_.speed / spacing_ + 2;
        sim.reserveFluidParticles(sim.fluid().size() + std::size_t(layers * double(layer_.size())));
    }
}

bool Emitter::blocked(const Simulation& sim, const Vec3d& offset) const {
    // Any fluid particle closer than r to a new position (the lattice has 2r): a slab of ±2r around
    // the layer's plane first, then the distances.
    const Vec3d n = s_.direction.normalized();
    const double r = 0.5 * spacing_, reach = 2 * spacing_;
    const double extent = s_.halfExtents.norm() + reach;
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    bool blocked = false;
    for (std::size_t i = 0, count = sim.fluid().size(); i < count && !blocked; ++i) {
        const Vec3d d = x[i].cast<double>() - offset;
        const double along = d.dot(n);
        if (std::abs(along) > reach || (d - along * n).norm() > extent) continue;
        for (const Vec3d& p : layer_)
            if ((d - p).squaredNorm() < r * r) blocked = true;
    }
    // Distributed: any process's particles block it (the store holds this process's own here).
    return sim.maxOverProcesses(blocked ? 1.0 : 0.0) > 0;
}

void Emitter::restoreState(const std::vector<double>& state) {
    if (state.size() != 1) throw std::invalid_argument("emitter: saved state has " + std::to_string(state.size()) + " values, expected 1");
    travelled_ = state[0];
}

void Emitter::beforeNeighborhood(Simulation& sim) {
    const double t = sim.time();
    if (t < s_.startTime || t >= s_.endTime) return;
    const Vec3d n = s_.direction.normalized();
    const Vec3 vel = (s_.speed * n).cast<Real>();
    // The inflow zone (the first 2r past the rectangle) moves at U like a piston: freshly emitted layers
    // would otherwise be pushed back by the pressure of the water ahead and stall the inflow.
    {
        Vec3* x = sim.fluid().get<Vec3>("x").data();
        Vec3* v = sim.fluid().get<Vec3>("v").data();
        const double margin = 0.5 * spacing_;
        for (std::size_t i = 0, count = sim.fluid().size(); i < count; ++i) {
            const Vec3d d = x[i].cast<double>() - s_.centre;
            const double along = d.dot(n);
            if (along < -margin || along >= spacing_) continue;
            const Vec3d lateral = d - along * n;
            if (std::abs(lateral.dot(axisA_)) > s_.halfExtents.x() + margin) continue;
            if (sim.dimension() == 3 && std::abs(lateral.dot(axisB_)) > s_.halfExtents.y() + margin) continue;
            v[i] = vel;
        }
    }
    // The step about to run moves the last layer by U Δt (Δt of the previous step: the new one is not
    // known yet; the lattice stays consistent because the layers are placed by the distance travelled).
    // (A relative slack: U Δt summed over steps lands on 2r up to round-off, and missing it by 1e-17
    // would delay every layer by a step.)
    const double due = spacing_ * (1 - 1e-9);
    while (travelled_ >= due) {
        const Vec3d offset = s_.centre + std::max(0.0, travelled_ - spacing_) * n;
        if (blocked(sim, offset)) {
            // The water ahead has not moved on (it piled up against something): emitting now would put
            // particles on top of others. Wait, and count the inflow as late rather than overlap it.
            travelled_ = spacing_;
            break;
        }
        travelled_ = std::max(0.0, travelled_ - spacing_);
        for (std::size_t k = 0; k < layer_.size(); ++k) {
            x_[k] = (offset + layer_[k]).cast<Real>();
            v_[k] = vel;
        }
        sim.emitFluidParticles(x_.data(), v_.data(), layer_.size());
    }
    travelled_ += s_.speed * sim.dt();
}

void Sink::beforeNeighborhood(Simulation& sim) {
    const std::size_t n = sim.fluid().size();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    remove_.resize(n);
    bool any = false;
    for (std::size_t i = 0; i < n; ++i) {
        remove_[i] = region_.contains(x[i].cast<double>()) ? 1 : 0;
        any |= remove_[i] != 0;
    }
    if (any || sim.distribution()) sim.removeFluidParticles(remove_.data());  // collective when distributed
}

}  // namespace swirl
