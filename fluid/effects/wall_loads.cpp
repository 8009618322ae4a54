#include "fluid/effects/wall_loads.h"

#include "fluid/dfsph.h"
#include "fluid/parallel.h"
#include "fluid/simulation.h"

#include <stdexcept>

namespace swirl {

WallLoads::WallLoads(std::vector<LoadRegion> regions) : regions_(std::move(regions)) {
    if (regions_.size() > std::size_t(kMaxRegions))
        throw std::invalid_argument("wall loads: at most " + std::to_string(kMaxRegions) + " regions");
    for (const LoadRegion& r : regions_)
        if (!(r.clock.rateHz > 0)) throw std::invalid_argument("wall loads: the sampling rate must be positive");
    loads_.resize(regions_.size());
    impulse_.assign(2 * regions_.size(), Vec3d::Zero());
    window_.assign(regions_.size(), 0.0);
    due_.assign(regions_.size(), false);
}

void WallLoads::attach(Simulation& sim) {
    mask_.assign(sim.boundary().size(), 0);
    partial_.assign(chunkCount(sim.fluid().size()) * regions_.size() * 2, Vec3d::Zero());
}

void WallLoads::afterPressure(Simulation& sim) {
    const double dt = sim.dt();
    markSamples(sim);
    accumulate(sim);
    // This process's impulse over each region's window; the processes' sums are added only when a sample is due.
    for (std::size_t k = 0; k < totals_.size(); ++k) impulse_[k] += totals_[k] * dt;
    bool anyDue = false;
    for (std::size_t r = 0; r < regions_.size(); ++r) {
        window_[r] += dt;
        due_[r] = regions_[r].clock.dueAtEndOf(sim.time(), sim.time() + dt);
        anyDue = anyDue || due_[r];
    }
    if (!anyDue) return;
    reduced_ = impulse_;
    sim.sumOverProcesses(reduced_.data()->data(), int(3 * reduced_.size()));
    for (std::size_t r = 0; r < regions_.size(); ++r) {
        if (!due_[r]) continue;
        loads_[r].force = reduced_[2 * r] / window_[r];
        loads_[r].moment = reduced_[2 * r + 1] / window_[r];
        impulse_[2 * r] = impulse_[2 * r + 1] = Vec3d::Zero();
        window_[r] = 0;
    }
}

std::vector<double> WallLoads::saveState() const {
    std::vector<double> state;
    for (std::size_t r = 0; r < regions_.size(); ++r) {
        for (int k = 0; k < 2; ++k)
            for (int a = 0; a < 3; ++a) state.push_back(impulse_[2 * r + std::size_t(k)][a]);
        state.push_back(window_[r]);
    }
    return state;
}

void WallLoads::restoreState(const std::vector<double>& state) {
    if (state.size() != 7 * regions_.size())
        throw std::invalid_argument(name() + ": expected " + std::to_string(7 * regions_.size()) + " saved values, got " +
                                    std::to_string(state.size()));
    for (std::size_t r = 0; r < regions_.size(); ++r) {
        const double* v = state.data() + 7 * r;
        impulse_[2 * r] = Vec3d(v[0], v[1], v[2]);
        impulse_[2 * r + 1] = Vec3d(v[3], v[4], v[5]);
        window_[r] = v[6];
    }
}

// Bodies' samples are re-placed every step, so membership is decided again at every evaluation.
void WallLoads::markSamples(const Simulation& sim) {
    const std::size_t nb = sim.boundary().size();
    if (mask_.size() < nb) mask_.resize(nb);  // only if boundary samples were added after attach
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    for (RegionLoad& l : loads_) l.samples = 0, l.sampleVolume = 0;
    for (std::size_t b = 0; b < nb; ++b) {
        std::uint64_t m = 0;
        const Vec3d p = xb[b].cast<double>();
        for (std::size_t r = 0; r < regions_.size(); ++r)
            if (regions_[r].box.contains(p)) {
                m |= std::uint64_t(1) << r;
                ++loads_[r].samples;
                loads_[r].sampleVolume += double(psi[b]);
            }
        mask_[b] = m;
    }
}

void WallLoads::accumulate(Simulation& sim) {
    const std::size_t n = sim.ownedCount(), regions = regions_.size();
    const std::size_t need = chunkCount(n) * regions * 2;
    if (partial_.size() < need) partial_.resize(need);  // only when emitters grew the fluid
    const auto& bn = sim.boundaryNeighbors();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    const Real* psi = sim.boundary().get<Real>("volume").data();
    const Real* kd = sim.fluid().get<Real>("dfsph.kappa").data();
    const Real* kv = sim.fluid().get<Real>("dfsph.kappa_v").data();
    // The divergence solve's impulse, as a force over this step (DfsphSolver::addPressureReactions).
    const double wv = sim.pressureSolver().divergenceImpulseWeight(sim);
    const double m = sim.particleMass();
    forEachChunk(n, [&](std::size_t begin, std::size_t end) {
        Vec3d* acc = partial_.data() + (begin / kChunk) * regions * 2;
        for (std::size_t k = 0; k < regions * 2; ++k) acc[k] = Vec3d::Zero();
        for (std::size_t i = begin; i < end; ++i) {
            const double stiffness = double(kd[i]) + wv * double(kv[i]);  // k_i
            if (stiffness == 0.0) continue;
            const Index* nb = bn.begin(i);
            const Real* fb = bn.gradFactors(i);
            for (Index q = 0, c = bn.count(i); q < c; ++q) {
                const std::uint64_t bits = mask_[nb[q]];
                if (!bits) continue;
                const Vec3d xbb = xb[nb[q]].cast<double>();
                const Vec3d f = (m * stiffness * double(psi[nb[q]]) * double(fb[q])) * (x[i].cast<double>() - xbb);  // m k ψ ∇W_ib
                for (std::size_t r = 0; r < regions; ++r)
                    if (bits >> r & 1u) {
                        acc[2 * r] += f;
                        acc[2 * r + 1] += (xbb - regions_[r].momentPoint).cross(f);
                    }
            }
        }
    });
    // The chunks' sums in chunk order: this process's force and moment per region in this step.
    totals_.assign(2 * regions, Vec3d::Zero());
    for (std::size_t c = 0; c < chunkCount(n); ++c)
        for (std::size_t k = 0; k < 2 * regions; ++k) totals_[k] += partial_[c * regions * 2 + k];
}

}  // namespace swirl
