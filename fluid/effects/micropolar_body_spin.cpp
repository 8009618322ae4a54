#include "fluid/effects/micropolar_body_spin.h"

#include "fluid/boundary_reactions.h"
#include "fluid/parallel.h"
#include "fluid/simulation.h"

#include <Eigen/LU>

#include <algorithm>

namespace swirl {

// a_ib = μ η Σ_{b ∈ body} ψ_b W_ib for the moving bodies next to particle i (micropolar_body_spin.h).
MicropolarBodySpin::Touches MicropolarBodySpin::touches(const Samples& s, std::size_t i) {
    Touches t;
    const NeighborList& bn = s.neighbors;
    const Index* nb = bn.begin(i);
    const Real* W = bn.kernelValues(i);
    for (Index n = 0, count = bn.count(i); n < count; ++n) {
        const Index b = nb[n];
        if (std::size_t(b) < s.movingBegin) continue;
        const std::int32_t body = s.reactions.bodyOf(b);
        if (body == BoundaryReactions::kNoBody) continue;
        const double a = s.muEta * double(s.psi[b]) * double(W[n]);
        int k = 0;
        while (k < t.count && t.body[k] != body) ++k;
        if (k == t.count) {
            if (t.count == kMaxBodies) continue;
            t.body[k] = body, t.a[k] = 0, ++t.count;
        }
        t.a[k] += a;
        t.total += a;
    }
    return t;
}

void MicropolarBodySpin::apply(Simulation& sim, Vec3* omega, double eta, double theta) {
    BoundaryReactions* reactions = sim.boundaryReactions();
    const std::size_t n = sim.ownedCount();
    if (!reactions || eta == 0 || n == 0 || sim.movingBoundaryBegin() >= sim.boundary().size()) return;
    const std::size_t bodies = std::size_t(reactions->bodyCount()), chunks = chunkCount(n);
    const double mu = theta * sim.particleMass(), muEta = mu * eta, dt = sim.dt();
    const Vec3* wb = sim.boundary().get<Vec3>("omega").data();
    const Samples samples{sim.boundaryNeighbors(), *reactions, sim.boundary().get<Real>("volume").data(),
                          sim.movingBoundaryBegin(), muEta};
    if (weight_.size() < chunks * bodies) weight_.resize(chunks * bodies), weighted_.resize(chunks * bodies),
                                          chunkTorque_.resize(chunks * bodies);
    spin_.assign(bodies, Vec3d::Zero());
    newSpin_.assign(bodies, Vec3d::Zero());
    torque_.assign(bodies, Vec3d::Zero());
    // Every sample of a body carries the body's Ω (RigidCoupling::replaceSamples).
    for (std::size_t b = sim.movingBoundaryBegin(); b < sim.boundary().size(); ++b)
        if (const std::int32_t body = reactions->bodyOf(Index(b)); body != BoundaryReactions::kNoBody)
            spin_[std::size_t(body)] = wb[b].cast<double>();

    // Pass 1: B = Σ b_i and S = Σ b_i ω_i per body, per chunk (summed in chunk order below).
    forEachChunk(n, [&](std::size_t begin, std::size_t end) {
        double* wgt = weight_.data() + (begin / kChunk) * bodies;
        Vec3d* sum = weighted_.data() + (begin / kChunk) * bodies;
        std::fill(wgt, wgt + bodies, 0.0);
        std::fill(sum, sum + bodies, Vec3d::Zero());
        for (std::size_t i = begin; i < end; ++i) {
            const Touches t = touches(samples, i);
            for (int k = 0; k < t.count; ++k) {
                const double b = t.a[k] * mu / (mu + t.total);
                wgt[t.body[k]] += b;
                sum[t.body[k]] += b * omega[i].cast<double>();
            }
        }
    });
    // Ω' = (1 + B I⁻¹)⁻¹ (Ω + I⁻¹ S) per body; I⁻¹ = 0 (velocity-driven) gives Ω' = Ω.
    const std::vector<BodyResponse>& responses = reactions->responses();
    sums_.assign(4 * bodies, 0.0);  // B, S per body; over every process's fluid when distributed
    for (std::size_t body = 0; body < bodies; ++body)
        for (std::size_t c = 0; c < chunks; ++c) {
            sums_[4 * body] += weight_[c * bodies + body];
            for (int a = 0; a < 3; ++a) sums_[4 * body + 1 + a] += weighted_[c * bodies + body][a];
        }
    sim.sumOverProcesses(sums_.data(), int(sums_.size()));
    for (std::size_t body = 0; body < bodies; ++body) {
        const double B = sums_[4 * body];
        const Vec3d S(sums_[4 * body + 1], sums_[4 * body + 2], sums_[4 * body + 3]);
        const Eigen::Matrix3d invI = body < responses.size() ? responses[body].inverseInertia : Eigen::Matrix3d::Zero();
        newSpin_[body] = (Eigen::Matrix3d::Identity() + B * invI).partialPivLu().solve(spin_[body] + invI * S);
    }
    // Pass 2: ω_i' = (μ ω_i + Σ a_ib Ω_b') / (μ + Σ a_ib); each body's torque Σ a_ib (ω_i' − Ω_b') / Δt from
    // that same ω_i', so that fluid and bodies exchange exactly.
    forEachChunk(n, [&](std::size_t begin, std::size_t end) {
        Vec3d* tq = chunkTorque_.data() + (begin / kChunk) * bodies;
        std::fill(tq, tq + bodies, Vec3d::Zero());
        for (std::size_t i = begin; i < end; ++i) {
            const Touches t = touches(samples, i);
            if (t.count == 0) continue;
            Vec3d target = mu * omega[i].cast<double>();
            for (int k = 0; k < t.count; ++k) target += t.a[k] * newSpin_[std::size_t(t.body[k])];
            omega[i] = (target / (mu + t.total)).cast<Real>();
            const Vec3d w = omega[i].cast<double>();  // as stored: the torque is the stored change's opposite
            for (int k = 0; k < t.count; ++k) tq[t.body[k]] += t.a[k] * (w - newSpin_[std::size_t(t.body[k])]);
        }
    });
    for (std::size_t body = 0; body < bodies; ++body) {
        for (std::size_t c = 0; c < chunks; ++c) torque_[body] += chunkTorque_[c * bodies + body];
        torque_[body] /= dt;
        reactions->addTorque(std::int32_t(body), torque_[body]);
    }
}

}  // namespace swirl
