#include "fluid/effects/emitter.h"

#include "fluid/simulation.h"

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

void Emitter::beforeNeighborhood(Simulation& sim) {
    const double t = sim.time();
    if (t < s_.startTime || t >= s_.endTime) return;
    const Vec3d n = s_.direction.normalized();
    const Vec3 vel = (s_.speed * n).cast<Real>();
    // The step about to run moves the last layer by U Δt (Δt of the previous step: the new one is not
    // known yet; the lattice stays consistent because the layers are placed by the distance travelled).
    while (travelled_ >= spacing_) {
        travelled_ -= spacing_;
        const Vec3d offset = s_.centre + travelled_ * n;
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
    if (any) sim.removeFluidParticles(remove_.data());
}

}  // namespace swirl
