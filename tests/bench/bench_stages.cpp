// Micro-benchmarks of the step's stages (Google Benchmark), each on a dam break that has run long enough to
// be moving (the bench scene, 0.3 s in: the block has hit the floor and runs along it), with 1 and 2 threads. Every benchmark reports items_per_second =
// fluid particles processed, and `per_particle` = seconds per fluid particle (the inverse).
//   bench_stages [--radius R] [--warmup-time T] [google-benchmark flags, e.g. --benchmark_filter=Density]
// R: particle radius of the scenes (default 0.01 m: 125,000 fluid particles). Stages:
//   NeighborSearch      Simulation::updateNeighborhoods (grid build, both searches, kernel sums)
//   Densities           Simulation::computeDensities (from the sums the search took)
//   DfsphFactor         DfsphSolver::computeFactors (α)
//   DensityIteration    DfsphSolver::applySystem after solveDensity: the two neighbor passes of one CG
//                       iteration on the density solve's active set (q = Δt² D M p)
//   DivergenceIteration the same on the divergence solve's active set
//   MicropolarTerms     Micropolar::computeFactors + addAccelerations: the model's one neighbor loop (transfer
//                       terms, ω-XSPH rate), which also computes the DFSPH factors: the model's own share is
//                       this less DfsphFactor
//   Xsph                Xsph::beforePressure
//   BodyReplacement     RigidCoupling::replaceSamples + Simulation::refreshMovingBoundary (propeller bench)
//   VdbSurface          buildSurface (OpenVDB level set) of the moving dam break
//   Triad               STREAM triad a = b + s c over 3 × 64 MiB of doubles (the machine's memory bandwidth;
//                       bytes_per_second counts 24 B per element, as STREAM does, not the write-allocate)
// Probes, not stages (docs/performance.md, "Half neighbour lists: a probe"): one thread, fluid pairs only, one
// particle at a time, the CG iteration's two passes (M p, then D M p) written two ways on the same state:
//   PairPassesFullList  every pair seen from both particles, as the solver's lists hold them (gathers only)
//   PairPassesHalfList  each pair once, from its lower index, its term added to the other particle (a scatter)
//   PairPassesFullListThreads / PairPassesHalfListRanges  the same with 1 or 2 threads: the full form over
//                       particle chunks, the half form in 16 fixed ranges whose terms for later ranges are deferred
//                       and applied in source order (the same result for any thread count)
//   PairPassesHalfInsideRanges  the same 16 ranges with no deferred terms: a pair inside a range stored once and
//                       scattered, a pair between ranges stored in both lists and gathered (the same result for any
//                       thread count)
#include "app/scene/scene.h"
#include "app/render/vdb_export.h"
#include "coupling/rigid_coupling.h"
#include "fluid/effects/micropolar.h"
#include "fluid/effects/xsph.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

using namespace swirl;

namespace {

double gRadius = 0.01;
double gWarmupTime = 0.3;  // s simulated before measuring

std::string scenePath(const std::string& name) { return std::string(SWIRL_SOURCE_DIR) + "/assets/scenes/" + name; }

// Scenes are built once per process (lazily, only those a filter asks for) and stepped past the start.
BuiltScene& scene(const std::string& key) {
    static std::map<std::string, BuiltScene> scenes;
    auto it = scenes.find(key);
    if (it != scenes.end()) return it->second;
    std::vector<std::string> sets{"simulation.particle_radius=" + std::to_string(gRadius), "outputs={}"};
    std::string file = "bench/dam_break_118k.json";
    if (key == "xsph") sets.push_back("effects.xsph.epsilon=0.002");
    if (key == "micropolar") file = "bench/dam_break_118k_micropolar.json";
    if (key == "propeller") {
        file = "bench/propeller_bench.json";
        sets = {"outputs={}"};
    }
    BuiltScene s = buildScene(loadScene(scenePath(file), sets), scenePath(file));
    const double until = key == "propeller" ? 0.1 : gWarmupTime;
    while (s.simulation->time() < until - 1e-12) s.simulation->step(until);
    return scenes.emplace(key, std::move(s)).first->second;
}

void perParticle(benchmark::State& state, std::size_t n) {
    state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(n));
    state.counters["particles"] = double(n);
    state.counters["per_particle"] =
        benchmark::Counter(double(state.iterations()) * double(n), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Threads from the benchmark's argument; the limit is TBB's global one, so every parallel_for in the stage obeys it.
std::unique_ptr<tbb::global_control> threads(const benchmark::State& state) {
    return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(0)));
}

void NeighborSearch(benchmark::State& state) {
    Simulation& sim = *scene("plain").simulation;
    auto limit = threads(state);
    for (auto _ : state) sim.updateNeighborhoods();
    perParticle(state, sim.fluid().size());
    state.counters["fluid_pairs_per_particle"] = double(sim.fluidNeighbors().totalPairs()) / double(sim.fluid().size());
    state.counters["boundary_pairs_per_particle"] =
        double(sim.boundaryNeighbors().totalPairs()) / double(sim.fluid().size());
}

void Densities(benchmark::State& state) {
    Simulation& sim = *scene("plain").simulation;
    auto limit = threads(state);
    sim.updateNeighborhoods();
    for (auto _ : state) sim.computeDensities();
    perParticle(state, sim.fluid().size());
}

void DfsphFactor(benchmark::State& state) {
    Simulation& sim = *scene("plain").simulation;
    auto limit = threads(state);
    sim.updateNeighborhoods();
    sim.computeDensities();
    for (auto _ : state) sim.pressureSolver().computeFactors(sim);
    perParticle(state, sim.fluid().size());
}

// One CG iteration's neighbor passes on the active set that `solve` leaves; the direction is the density
// solve's κ (non-zero inside the fluid, zero at the free surface, like a CG direction).
template <bool Divergence>
void SolverIteration(benchmark::State& state) {
    Simulation& sim = *scene("plain").simulation;
    auto limit = threads(state);
    sim.updateNeighborhoods();
    sim.computeDensities();
    DfsphSolver& solver = sim.pressureSolver();
    solver.computeFactors(sim);
    StepReport report;
    if (Divergence) solver.solveDivergence(sim, report);
    else solver.solveDensity(sim, report);
    std::vector<Real> p(solver.densityStiffness().data(), solver.densityStiffness().data() + sim.fluid().size());
    std::vector<Real> q(p.size());
    for (auto _ : state) {
        solver.applySystem(sim, p.data(), q.data(), sim.dt());
        benchmark::DoNotOptimize(q.data());
    }
    perParticle(state, sim.fluid().size());
    state.counters["solve_iterations"] = Divergence ? report.divergenceIterations : report.pressureIterations;
}

void DensityIteration(benchmark::State& state) { SolverIteration<false>(state); }
void DivergenceIteration(benchmark::State& state) { SolverIteration<true>(state); }

void MicropolarTerms(benchmark::State& state) {
    Simulation& sim = *scene("micropolar").simulation;
    auto limit = threads(state);
    Micropolar* mp = sim.findEffect<Micropolar>();
    if (!mp) return state.SkipWithError("the micropolar bench scene has no micropolar effect");
    sim.updateNeighborhoods();
    sim.computeDensities();
    // The paper mode would accumulate into a (the bench scene's bounded mode does not); the step zeroes it in
    // integrateVelocities.
    auto& a = sim.fluid().get<Vec3>("a");
    for (auto _ : state) {
        mp->computeFactors(sim);
        mp->addAccelerations(sim);
        state.PauseTiming();
        for (std::size_t i = 0; i < sim.fluid().size(); ++i) a[i].setZero();
        state.ResumeTiming();
    }
    perParticle(state, sim.fluid().size());
}

void XsphFilter(benchmark::State& state) {
    Simulation& sim = *scene("xsph").simulation;
    auto limit = threads(state);
    Xsph* x = sim.findEffect<Xsph>();
    if (!x) return state.SkipWithError("the xsph scene has no xsph effect");
    sim.updateNeighborhoods();
    sim.computeDensities();
    for (auto _ : state) x->beforePressure(sim);  // smooths v a little more each time; the cost does not change
    perParticle(state, sim.fluid().size());
}

void BodyReplacement(benchmark::State& state) {
    BuiltScene& s = scene("propeller");
    Simulation& sim = *s.simulation;
    auto limit = threads(state);
    if (!s.rigid) return state.SkipWithError("the propeller bench has no rigid bodies");
    for (auto _ : state) {
        s.rigid->replaceSamples(sim);
        sim.refreshMovingBoundary();
    }
    perParticle(state, sim.fluid().size());
    state.counters["moving_samples"] = double(s.rigid->movingSampleCount());
    state.counters["boundary_samples"] = double(sim.boundary().size());
}

void VdbSurface(benchmark::State& state) {
    Simulation& sim = *scene("plain").simulation;
    auto limit = threads(state);
    static bool initialised = (openvdb::initialize(), true);
    (void)initialised;
    const ParticleView view = viewOf(sim);
    for (auto _ : state) {
        auto grid = buildSurface(view, SurfaceSettings{});
        state.counters["active_voxels"] = double(grid->activeVoxelCount());
    }
    perParticle(state, sim.fluid().size());
}

void Triad(benchmark::State& state) {
    const std::size_t n = std::size_t(1) << 23;  // 64 MiB per array: far beyond the last-level cache
    auto limit = threads(state);
    const std::size_t parts = std::size_t(state.range(0));
    std::unique_ptr<double[]> a(new double[n]), b(new double[n]), c(new double[n]);
    // First touch by the thread that uses the part later.
    auto blocks = [&](auto&& f) {
        tbb::parallel_for(std::size_t(0), parts, [&](std::size_t k) { f(k * n / parts, (k + 1) * n / parts); },
                          tbb::static_partitioner());
    };
    blocks([&](std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) a[i] = 0, b[i] = 1, c[i] = 2;
    });
    const double s = 3;
    for (auto _ : state) {
        blocks([&](std::size_t lo, std::size_t hi) {
            double* __restrict ap = a.get();
            const double* __restrict bp = b.get();
            const double* __restrict cp = c.get();
            for (std::size_t i = lo; i < hi; ++i) ap[i] = bp[i] + s * cp[i];
        });
        benchmark::ClobberMemory();
    }
    state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(3 * sizeof(double) * n));
}

// The probes' two forms of one CG iteration's passes over the fluid pairs: q = D M p with (M p)_i =
// Σ_j (p_i + p_j) f_ij x_ij and q_i = Σ_j f_ij x_ij · ((M p)_i − (M p)_j); V, Δt² and the boundary terms left out.
struct PairPassProbe {
    const NeighborList& list;
    const Vec3* x;
    std::size_t n;
    std::vector<Real> p;
    std::vector<Vec3> mp;
    std::vector<Real> q;
    std::vector<Index> halfStart, halfIds;  // CSR of the pairs j > i
    std::vector<Real> halfF;

    explicit PairPassProbe(Simulation& sim)
        : list(sim.fluidNeighbors()), x(sim.fluid().get<Vec3>("x").data()), n(sim.ownedCount()), mp(n), q(n),
          halfStart(n + 1, 0) {
        const Real* kappa = sim.pressureSolver().densityStiffness().data();
        p.assign(kappa, kappa + n);
        for (std::size_t i = 0; i < n; ++i) {
            const Index* nb = list.begin(i);
            const Real* f = list.gradFactors(i);
            for (Index k = 0; k < list.count(i); ++k)
                if (nb[k] > i) halfIds.push_back(nb[k]), halfF.push_back(f[k]);
            halfStart[i + 1] = Index(halfIds.size());
        }
    }
    // The full form's two passes over particles [b, e): gathers only, so any split of the range gives the same q.
    void fullGradient(std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
            const Vec3 xi = x[i];
            const Real pi = p[i];
            const Index* nb = list.begin(i);
            const Real* f = list.gradFactors(i);
            Vec3 s = Vec3::Zero();
            for (Index k = 0, c = list.count(i); k < c; ++k) s += ((pi + p[nb[k]]) * f[k]) * (xi - x[nb[k]]);
            mp[i] = s;
        }
    }
    void fullDivergence(std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
            const Vec3 xi = x[i], mi = mp[i];
            const Index* nb = list.begin(i);
            const Real* f = list.gradFactors(i);
            Real s = 0;
            for (Index k = 0, c = list.count(i); k < c; ++k) s += f[k] * (xi - x[nb[k]]).dot(mi - mp[nb[k]]);
            q[i] = s;
        }
    }
    void full() {
        fullGradient(0, n);
        fullDivergence(0, n);
    }
    void fullParallel() {
        const tbb::blocked_range<std::size_t> all(0, n, 512);
        tbb::parallel_for(all, [&](const tbb::blocked_range<std::size_t>& r) { fullGradient(r.begin(), r.end()); });
        tbb::parallel_for(all, [&](const tbb::blocked_range<std::size_t>& r) { fullDivergence(r.begin(), r.end()); });
    }

    // The half form in R fixed ranges. When the list is laid out, each particle's pairs are split into those
    // inside its range (added to j directly) and those reaching a later range (their terms written to consecutive
    // slots); each range then adds the slots aimed at it, grouped by (source range, target range) in source order.
    // The result does not depend on the thread count.
    static constexpr std::size_t kRanges = 16;
    std::vector<Index> rIds, rSplit;  // the half pairs reordered: per i, [halfStart, rSplit) inside, [rSplit, end) cross
    std::vector<Real> rF;
    std::vector<Index> crossBase;     // per source range: its first slot
    std::vector<Index> bucketStart;   // per (source, target): first entry of bucketSlot; kRanges * kRanges + 1 entries
    std::vector<Index> bucketSlot, bucketTarget;
    std::vector<Vec3> slotV;
    std::vector<Real> slotS;
    std::size_t rangeBegin(std::size_t r) const { return r * n / kRanges; }
    std::size_t rangeOf(std::size_t j) const {
        std::size_t r = std::min(kRanges - 1, j * kRanges / n);
        while (r + 1 < kRanges && rangeBegin(r + 1) <= j) ++r;
        while (rangeBegin(r) > j) --r;
        return r;
    }
    void layOutRanges() {
        rIds.resize(halfIds.size());
        rF.resize(halfF.size());
        rSplit.resize(n);
        crossBase.assign(kRanges + 1, 0);
        std::vector<std::vector<std::pair<Index, Index>>> buckets(kRanges * kRanges);  // (slot, j)
        Index slot = 0;
        for (std::size_t r = 0; r < kRanges; ++r) {
            const std::size_t e = rangeBegin(r + 1);
            crossBase[r] = slot;
            for (std::size_t i = rangeBegin(r); i < e; ++i) {
                Index w = halfStart[i];
                for (Index k = halfStart[i]; k < halfStart[i + 1]; ++k)
                    if (halfIds[k] < e) rIds[w] = halfIds[k], rF[w++] = halfF[k];
                rSplit[i] = w;
                for (Index k = halfStart[i]; k < halfStart[i + 1]; ++k)
                    if (halfIds[k] >= e) {
                        rIds[w] = halfIds[k], rF[w++] = halfF[k];
                        buckets[r * kRanges + rangeOf(halfIds[k])].push_back({slot++, halfIds[k]});
                    }
            }
        }
        crossBase[kRanges] = slot;
        bucketStart.assign(kRanges * kRanges + 1, 0);
        for (std::size_t b = 0; b < kRanges * kRanges; ++b) {
            bucketStart[b + 1] = bucketStart[b] + Index(buckets[b].size());
            for (const auto& [sl, j] : buckets[b]) bucketSlot.push_back(sl), bucketTarget.push_back(j);
        }
        slotV.resize(slot);
        slotS.resize(slot);
    }
    template <class T>
    void applySlots(T* out, const T* slots) {
        tbb::parallel_for(std::size_t(0), kRanges, [&](std::size_t r) {
            for (std::size_t src = 0; src < r; ++src)
                for (Index k = bucketStart[src * kRanges + r]; k < bucketStart[src * kRanges + r + 1]; ++k)
                    out[bucketTarget[k]] += slots[bucketSlot[k]];
        });
    }
    void halfParallel() {
        if (crossBase.empty()) layOutRanges();
        const Real* P = p.data();
        const Vec3* X = x;
        Vec3* M = mp.data();
        Real* Q = q.data();
        const Index* hs = halfStart.data();
        const Index* split = rSplit.data();
        const Index* hj = rIds.data();
        const Real* hf = rF.data();
        Vec3* sv = slotV.data();
        Real* ss = slotS.data();
        tbb::parallel_for(std::size_t(0), kRanges, [&](std::size_t r) {
            const std::size_t b = rangeBegin(r), e = rangeBegin(r + 1);
            Vec3* slots = sv + crossBase[r];
            for (std::size_t i = b; i < e; ++i) M[i] = Vec3::Zero();
            for (std::size_t i = b; i < e; ++i) {
                const Vec3 xi = X[i];
                const Real pi = P[i];
                Vec3 s = Vec3::Zero();
                Index k = hs[i];
                for (const Index m = split[i]; k < m; ++k) {
                    const Index j = hj[k];
                    const Vec3 t = ((pi + P[j]) * hf[k]) * (xi - X[j]);
                    s += t;
                    M[j] -= t;
                }
                for (const Index end = hs[i + 1]; k < end; ++k) {
                    const Index j = hj[k];
                    const Vec3 t = ((pi + P[j]) * hf[k]) * (xi - X[j]);
                    s += t;
                    *slots++ = -t;
                }
                M[i] += s;
            }
        });
        applySlots(M, sv);
        tbb::parallel_for(std::size_t(0), kRanges, [&](std::size_t r) {
            const std::size_t b = rangeBegin(r), e = rangeBegin(r + 1);
            Real* slots = ss + crossBase[r];
            for (std::size_t i = b; i < e; ++i) Q[i] = 0;
            for (std::size_t i = b; i < e; ++i) {
                const Vec3 xi = X[i], mi = M[i];
                Real s = 0;
                Index k = hs[i];
                for (const Index m = split[i]; k < m; ++k) {
                    const Index j = hj[k];
                    const Real t = hf[k] * (xi - X[j]).dot(mi - M[j]);
                    s += t;
                    Q[j] += t;
                }
                for (const Index end = hs[i + 1]; k < end; ++k) {
                    const Index j = hj[k];
                    const Real t = hf[k] * (xi - X[j]).dot(mi - M[j]);
                    s += t;
                    *slots++ = t;
                }
                Q[i] += s;
            }
        });
        applySlots(Q, ss);
    }

    // The same ranges without deferred terms: a pair inside a range is stored once and scattered, a pair between
    // two ranges is stored in both particles' lists and gathered by each (as in the full lists). No slots and no
    // second sweep; each particle's sums still take its pairs in a fixed order, so any thread count gives the same q.
    std::vector<Index> mStart, mSplit, mIds;  // per i: [mStart, mSplit) inside (j > i), [mSplit, mStart[i + 1]) other ranges
    std::vector<Real> mF;
    void layOutMixed() {
        mStart.assign(n + 1, 0);
        mSplit.assign(n, 0);
        mIds.clear();
        mF.clear();
        for (std::size_t r = 0; r < kRanges; ++r) {
            const std::size_t b = rangeBegin(r), e = rangeBegin(r + 1);
            for (std::size_t i = b; i < e; ++i) {
                const Index* nb = list.begin(i);
                const Real* f = list.gradFactors(i);
                for (Index k = 0; k < list.count(i); ++k)
                    if (nb[k] > i && nb[k] < e) mIds.push_back(nb[k]), mF.push_back(f[k]);
                mSplit[i] = Index(mIds.size());
                for (Index k = 0; k < list.count(i); ++k)
                    if (nb[k] < b || nb[k] >= e) mIds.push_back(nb[k]), mF.push_back(f[k]);
                mStart[i + 1] = Index(mIds.size());
            }
        }
    }
    void halfMixed() {
        if (mStart.empty()) layOutMixed();
        const Real* P = p.data();
        const Vec3* X = x;
        Vec3* M = mp.data();
        Real* Q = q.data();
        const Index* ms = mStart.data();
        const Index* split = mSplit.data();
        const Index* mj = mIds.data();
        const Real* mf = mF.data();
        tbb::parallel_for(std::size_t(0), kRanges, [&](std::size_t r) {
            const std::size_t b = rangeBegin(r), e = rangeBegin(r + 1);
            for (std::size_t i = b; i < e; ++i) M[i] = Vec3::Zero();
            for (std::size_t i = b; i < e; ++i) {
                const Vec3 xi = X[i];
                const Real pi = P[i];
                Vec3 s = Vec3::Zero();
                Index k = ms[i];
                for (const Index m = split[i]; k < m; ++k) {
                    const Index j = mj[k];
                    const Vec3 t = ((pi + P[j]) * mf[k]) * (xi - X[j]);
                    s += t;
                    M[j] -= t;
                }
                for (const Index end = ms[i + 1]; k < end; ++k) {
                    const Index j = mj[k];
                    s += ((pi + P[j]) * mf[k]) * (xi - X[j]);
                }
                M[i] += s;
            }
        });
        tbb::parallel_for(std::size_t(0), kRanges, [&](std::size_t r) {
            const std::size_t b = rangeBegin(r), e = rangeBegin(r + 1);
            for (std::size_t i = b; i < e; ++i) Q[i] = 0;
            for (std::size_t i = b; i < e; ++i) {
                const Vec3 xi = X[i], mi = M[i];
                Real s = 0;
                Index k = ms[i];
                for (const Index m = split[i]; k < m; ++k) {
                    const Index j = mj[k];
                    const Real t = mf[k] * (xi - X[j]).dot(mi - M[j]);
                    s += t;
                    Q[j] += t;
                }
                for (const Index end = ms[i + 1]; k < end; ++k) {
                    const Index j = mj[k];
                    s += mf[k] * (xi - X[j]).dot(mi - M[j]);
                }
                Q[i] += s;
            }
        });
    }

    void half() {
        std::fill(mp.begin(), mp.end(), Vec3::Zero());
        for (std::size_t i = 0; i < n; ++i) {
            const Vec3 xi = x[i];
            Vec3 s = Vec3::Zero();
            for (Index k = halfStart[i]; k < halfStart[i + 1]; ++k) {
                const Index j = halfIds[k];
                const Vec3 t = ((p[i] + p[j]) * halfF[k]) * (xi - x[j]);
                s += t;
                mp[j] -= t;  // x_ji = −x_ij
            }
            mp[i] += s;
        }
        std::fill(q.begin(), q.end(), Real(0));
        for (std::size_t i = 0; i < n; ++i) {
            const Vec3 xi = x[i], mi = mp[i];
            Real s = 0;
            for (Index k = halfStart[i]; k < halfStart[i + 1]; ++k) {
                const Index j = halfIds[k];
                const Real t = halfF[k] * (xi - x[j]).dot(mi - mp[j]);
                s += t;
                q[j] += t;  // symmetric in i and j
            }
            q[i] += s;
        }
    }
};

template <int Form>  // 0 full, 1 half, 2 full in parallel, 3 half in R ranges in parallel, 4 half inside ranges only
void PairPasses(benchmark::State& state) {
    constexpr bool Half = Form == 1 || Form == 3;
    Simulation& sim = *scene("plain").simulation;
    auto limit = threads(state);
    sim.updateNeighborhoods();
    PairPassProbe probe(sim);
    probe.full();
    const std::vector<Real> reference = probe.q;
    for (auto _ : state) {
        if (Form == 0) probe.full();
        else if (Form == 1) probe.half();
        else if (Form == 2) probe.fullParallel();
        else if (Form == 3) probe.halfParallel();
        else probe.halfMixed();
        benchmark::DoNotOptimize(probe.q.data());
    }
    double diff = 0, scale = 0;
    for (std::size_t i = 0; i < probe.n; ++i)
        diff = std::max(diff, double(std::abs(probe.q[i] - reference[i]))), scale = std::max(scale, double(std::abs(reference[i])));
    perParticle(state, probe.n);
    state.counters["pairs_per_particle"] =
        double(Form == 4 ? probe.mIds.size() : Half ? probe.halfIds.size() : 2 * probe.halfIds.size()) / double(probe.n);
    state.counters["max_rel_diff"] = scale > 0 ? diff / scale : 0;
}
void PairPassesFullList(benchmark::State& state) { PairPasses<0>(state); }
void PairPassesHalfList(benchmark::State& state) { PairPasses<1>(state); }
void PairPassesFullListThreads(benchmark::State& state) { PairPasses<2>(state); }
void PairPassesHalfListRanges(benchmark::State& state) { PairPasses<3>(state); }
void PairPassesHalfInsideRanges(benchmark::State& state) { PairPasses<4>(state); }

}  // namespace

BENCHMARK(NeighborSearch)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(Densities)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(DfsphFactor)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(DensityIteration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(DivergenceIteration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(MicropolarTerms)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(XsphFilter)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BodyReplacement)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(VdbSurface)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(Triad)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(PairPassesFullList)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(PairPassesHalfList)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(PairPassesFullListThreads)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(PairPassesHalfListRanges)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(PairPassesHalfInsideRanges)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) {
    // Our own flags first; the rest goes to Google Benchmark.
    std::vector<char*> rest{argv[0]};
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--radius") && i + 1 < argc) gRadius = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--warmup-time") && i + 1 < argc) gWarmupTime = std::atof(argv[++i]);
        else rest.push_back(argv[i]);
    }
    int n = int(rest.size());
    benchmark::Initialize(&n, rest.data());
    if (benchmark::ReportUnrecognizedArguments(n, rest.data())) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
