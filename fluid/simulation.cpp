// The step pipeline (DFSPH, Bender & Koschier 2017, Alg. 1), composed at initialize() from the effects
// the scene names. Every line of step() is one named, timed stage; a stage that no effect asks for is
// not in the pipeline at all.
#include "fluid/simulation.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace swirl {

Simulation::Simulation(const FluidSettings& settings) : settings_(settings) {
    if (settings_.dimension != 2 && settings_.dimension != 3)
        throw std::invalid_argument("dimension must be 2 or 3");
    kernel_.reset(Real(settings_.supportRadius()), settings_.dimension);
    // V = (2r)^d, corrected by the kernel's own lattice sum so that a particle inside a lattice of
    // spacing 2r has exactly ρ0: Σ_k W(x_k) (2r)^d = 1.00086 in 2D and 0.99997 in 3D for the cubic spline
    // at h = 4r. Without it a 2D block starts 0.086 % compressed, and the first constant-density solve
    // kicks a 0.5 m column apart at 0.4 m/s.
    double latticeSum = 0;
    const int reach = 3;
    const double d = settings_.spacing();
    for (int i = -reach; i <= reach; ++i)
        for (int j = -reach; j <= reach; ++j)
            for (int k = settings_.dimension == 3 ? -reach : 0; k <= (settings_.dimension == 3 ? reach : 0); ++k)
                latticeSum += double(kernel_.W(Vec3(Real(i * d), Real(j * d), Real(k * d))));
    volume_ = Real(1.0 / latticeSum);
    mass_ = Real(settings_.restDensity / latticeSum);
    x_ = &fluid_.add<Vec3>("x", Vec3::Zero());
    v_ = &fluid_.add<Vec3>("v", Vec3::Zero());
    a_ = &fluid_.add<Vec3>("a", Vec3::Zero());
    density_ = &fluid_.add<Real>("density", Real(settings_.restDensity));
    fluidKernelSum_ = &fluid_.addScratch<Real>("kernel_sum.fluid", Real(0));
    boundaryKernelSum_ = &fluid_.addScratch<Real>("kernel_sum.boundary", Real(0));
    registerBoundaryFields(boundary_);
    dfsph_.attach(fluid_, settings_.pressure.iteration);
}

Simulation::~Simulation() = default;

void Simulation::addFluidParticles(const std::vector<Vec3>& x, const std::vector<Vec3>& v) {
    if (initialized_) throw std::logic_error("addFluidParticles after initialize");
    const std::size_t n0 = fluid_.size();
    fluid_.resize(n0 + x.size());
    for (std::size_t k = 0; k < x.size(); ++k) {
        (*x_)[n0 + k] = x[k];
        (*v_)[n0 + k] = k < v.size() ? v[k] : Vec3::Zero();
    }
}

std::size_t Simulation::addBoundaryParticles(const std::vector<Vec3>& x, const std::vector<Vec3>& v, bool moving) {
    if (initialized_) throw std::logic_error("addBoundaryParticles after initialize");
    const std::size_t n0 = boundary_.size();
    if (moving && movingBoundaryBegin_ == std::size_t(-1)) movingBoundaryBegin_ = n0;
    if (!moving && movingBoundaryBegin_ != std::size_t(-1))
        throw std::logic_error("static boundary particles must be added before moving ones");
    boundary_.resize(n0 + x.size());
    auto& xb = boundary_.get<Vec3>("x");
    auto& vb = boundary_.get<Vec3>("v");
    for (std::size_t k = 0; k < x.size(); ++k) {
        xb[n0 + k] = x[k];
        vb[n0 + k] = k < v.size() ? v[k] : Vec3::Zero();
    }
    return n0;
}

void Simulation::emitFluidParticles(const Vec3* x, const Vec3* v, std::size_t n) {
    // Every process counts the layer and its energy; with a distribution one of them adds it (the others' sums
    // are then the same without a reduction).
    for (std::size_t k = 0; k < n; ++k) exchangedEnergy_ += particleEnergy(x[k], v[k]);
    emitted_ += n;
    if (distribution_ && !distribution_->takesNewParticles()) return distribution_->numberNewParticles(fluid_, n);
    const std::size_t n0 = fluid_.size();
    fluid_.resize(n0 + n);
    for (std::size_t k = 0; k < n; ++k) {
        (*x_)[n0 + k] = x[k];
        (*v_)[n0 + k] = v[k];
    }
    if (distribution_) distribution_->numberNewParticles(fluid_, n);
}

void Simulation::removeFluidParticles(const std::uint8_t* remove) {
    double local[2] = {0, 0};  // distributed: the energy and count of this process's removed particles
    for (std::size_t i = 0; i < fluid_.size(); ++i) {
        if (!remove[i]) continue;
        const double e = particleEnergy((*x_)[i], (*v_)[i]);
        if (distribution_) local[0] += e;
        else exchangedEnergy_ -= e;
    }
    const std::size_t n0 = fluid_.size();
    fluid_.removeFlagged(remove, sortOrder_);
    if (!distribution_) {
        removed_ += n0 - fluid_.size();
        return;
    }
    local[1] = double(n0 - fluid_.size());
    sumOverProcesses(local, 2);  // collective: every process calls it, removing or not
    exchangedEnergy_ -= local[0];
    removed_ += std::size_t(local[1]);
}

void Simulation::enableBoundaryReactions(std::vector<std::int32_t> bodyOf, int bodyCount) {
    if (bodyOf.size() != boundary_.size()) throw std::logic_error("enableBoundaryReactions: one body id per boundary particle");
    reactions_ = std::make_unique<BoundaryReactions>();
    reactions_->configure(std::move(bodyOf), bodyCount);
    dfsph_.enableBodyCoupling(fluid_, *reactions_);
}

void Simulation::addEffect(std::unique_ptr<Effect> effect) {
    if (initialized_) throw std::logic_error("addEffect after initialize");
    effects_.push_back(std::move(effect));
}

void Simulation::initialize() {
    // Cells of edge h. Cells of h/2 scan ~125 candidates per particle instead of ~216 (3D), but the 25
    // shorter runs cost as much as they save: no measurable difference on the bench scene, and 8× the cells.
    gridSpec_ = GridSpec::covering(settings_.domain.expanded(settings_.supportRadius()),
                                   settings_.supportRadius() * kCellFraction, settings_.dimension);
    buildBoundaryGrid();
    computeBoundaryVolumes(boundary_, boundaryGrid_, kernel_);
    volumeSubset_.reserve(boundary_.size());

    // The timer lists stages in pipeline order.
    auto schedule = [&](StageHook hook, std::vector<Scheduled>& list) {
        for (auto& e : effects_)
            if (has(e->hooks(), hook)) list.push_back({e.get(), timer_.add(e->name())});
    };
    for (auto& e : effects_) e->attach(*this);
    schedule(StageHook::BeforeNeighborhood, beforeNeighborhood_);
    if (distribution_) stages_.exchange = timer_.add("exchange");
    stages_.sort = timer_.add("sort");
    if (movingBoundaryBegin_ != std::size_t(-1)) stages_.boundaryRefresh = timer_.add("boundary refresh");
    stages_.neighborhood = timer_.add("neighborhood search");
    schedule(StageHook::AfterNeighborhood, afterNeighborhood_);
    stages_.densities = timer_.add("densities");
    for (auto& e : effects_) {
        if (!has(e->hooks(), StageHook::Factors)) continue;
        if (factorsEffect_) throw std::invalid_argument("effects '" + factorsEffect_->name() + "' and '" + e->name() +
                                                        "' both compute the DFSPH factors");
        factorsEffect_ = e.get();
    }
    stages_.factors = timer_.add(factorsEffect_ ? "dfsph factors + " + factorsEffect_->name() : "dfsph factors");
    if (settings_.pressure.divergenceSolve) stages_.divergence = timer_.add("divergence solve");
    schedule(StageHook::Accelerations, accelerations_);
    stages_.timeStep = timer_.add("time step");
    stages_.integrateVelocities = timer_.add("integrate velocities");
    schedule(StageHook::BeforePressure, beforePressure_);
    stages_.pressure = timer_.add("density solve");
    schedule(StageHook::AfterPressure, afterPressure_);
    stages_.integratePositions = timer_.add("integrate positions");
    schedule(StageHook::AfterStep, afterStep_);

    // Static samples keep their velocity (a lid): their fastest is taken once.
    const auto& vb = boundary_.get<Vec3>("v");
    const std::size_t staticEnd = std::min(movingBoundaryBegin_, boundary_.size());
    for (std::size_t b = 0; b < staticEnd; ++b) staticBoundarySpeed2_ = std::max(staticBoundarySpeed2_, double(vb[b].squaredNorm()));
    double diffusivity = 0;
    for (const auto& e : effects_) diffusivity = std::max(diffusivity, e->diffusivity());
    const double d = settings_.spacing();
    diffusionStep_ = diffusivity > 0 ? settings_.timeStep.viscousFactor * d * d / diffusivity
                                     : std::numeric_limits<double>::infinity();
    if (distribution_) {
        refuseWhatCannotRunDistributed();
        distribution_->attach(settings_);
        // Each particle's pairs in its last search, the work the re-cuts balance: persistent, so that it travels with
        // the particle and a checkpoint keeps it (a resumed run re-cuts as the uninterrupted one).
        pairs_ = &fluid_.add<float>(kPairsField, 1.0f);
        // The particles go to their owners, the regions cut by particle count (no pairs yet).
        workWeights_.assign(fluid_.size(), 1.0);
        distribution_->migrate(fluid_, &workWeights_);
        totalFluid_ = sumOverProcesses(double(ownedCount()));
    }
    const double fluidSpeed = diagnostics().maxSpeed;
    dt_ = stableStep(std::sqrt(std::max({fluidSpeed * fluidSpeed, staticBoundarySpeed2_, drivenBoundarySpeed_ * drivenBoundarySpeed_})));
    initialized_ = true;
}

double Simulation::stableStep(double maxSpeed) const {
    const auto& ts = settings_.timeStep;
    const double longest = std::max(ts.minStep, std::min(ts.maxStep, diffusionStep_));
    if (!(maxSpeed > 0)) return longest;
    return std::clamp(ts.cflFactor * 0.4 * settings_.spacing() / maxSpeed, ts.minStep, longest);
}

double Simulation::particleEnergy(const Vec3& x, const Vec3& v) const {
    return double(mass_) * (0.5 * v.cast<double>().squaredNorm() - gravity_.dot(x.cast<double>()));
}

void Simulation::step(double untilTime) {
    if (!initialized_) throw std::logic_error("step before initialize");
    exchangedEnergy_ = 0;
    externalPower_ = 0;
    physicalPower_ = 0;
    // The store holds this process's particles only while the effects before the search add and remove some.
    if (distribution_) stage(stages_.exchange, [&] { distribution_->dropHalo(fluid_); });
    for (auto& s : beforeNeighborhood_) stage(s.stage, [&] { s.effect->beforeNeighborhood(*this); });
    if (distribution_) stage(stages_.exchange, [&] { migrateParticles(); });
    if (settings_.sortEvery > 0 && steps_ % settings_.sortEvery == 0) stage(stages_.sort, [&] { sortParticles(); });
    if (distribution_) stage(stages_.exchange, [&] { distribution_->appendHalo(fluid_); });
    // The body reactions of this step, one accumulator per chunk of the particles stepped (their count is final
    // here: after the emitters, sinks and the exchange).
    if (reactions_) reactions_->reset(ownedCount());
    if (boundaryMoved_)
        stage(stages_.boundaryRefresh, [&] {
            refreshMovingBoundary();
            boundaryMoved_ = false;
        });
    stage(stages_.neighborhood, [&] { updateNeighborhoods(); });
    for (auto& s : afterNeighborhood_) stage(s.stage, [&] { s.effect->afterNeighborhood(*this); });
    stage(stages_.densities, [&] { computeDensities(); });
    stage(stages_.factors, [&] {
        if (factorsEffect_) factorsEffect_->computeFactors(*this);
        else dfsph_.computeFactors(*this);
    });
    if (settings_.pressure.divergenceSolve)
        stage(stages_.divergence, [&] { dfsph_.solveDivergence(*this, report_); });
    for (auto& s : accelerations_) stage(s.stage, [&] { s.effect->addAccelerations(*this); });
    stage(stages_.timeStep, [&] { computeTimeStep(untilTime); });
    stage(stages_.integrateVelocities, [&] { integrateVelocities(); });
    for (auto& s : beforePressure_) stage(s.stage, [&] { s.effect->beforePressure(*this); });
    stage(stages_.pressure, [&] { dfsph_.solveDensity(*this, report_); });
    for (auto& s : afterPressure_) stage(s.stage, [&] { s.effect->afterPressure(*this); });
    stage(stages_.integratePositions, [&] { integratePositions(); });
    time_ += dt_;
    ++steps_;
    for (auto& s : afterStep_) stage(s.stage, [&] { s.effect->afterStep(*this); });
}

void Simulation::setDistribution(Distribution* distribution) {
    if (initialized_) throw std::logic_error("setDistribution after initialize");
    distribution_ = distribution;
}

// The effects whose passes refresh the halo fields they read (docs/scale-out.md, "What is built").
static bool distributedEffect(const std::string& name) {
    return name == "gravity" || name == "xsph" || name == "viscosity" || name == "micropolar" ||
           name == "vorticity_confinement" || name == "rigid bodies" || name == "no-slip ghosts" || name == "emitter" ||
           name == "sink" || name == "wall loads" || name == "pressure average";
}

void Simulation::refuseWhatCannotRunDistributed() const {
    for (const auto& e : effects_)
        if (!distributedEffect(e->name()))
            throw std::invalid_argument("effect '" + e->name() + "' cannot run on several processes yet (docs/scale-out.md)");
}

void Simulation::sumOverProcesses(std::vector<Vec3d>& a, std::vector<Vec3d>& b, std::vector<double>& packed) const {
    if (!distribution_) return;
    const std::size_t na = 3 * a.size(), nb = 3 * b.size();
    packed.resize(na + nb);  // the sizes are fixed (one per body or region): sized once
    std::copy_n(a.data()->data(), na, packed.data());
    std::copy_n(b.data()->data(), nb, packed.data() + na);
    distribution_->sum(packed.data(), int(packed.size()));
    std::copy_n(packed.data(), na, a.data()->data());
    std::copy_n(packed.data() + na, nb, b.data()->data());
}

void Simulation::restoreDistributedState(const std::vector<std::uint64_t>& state) {
    if (!distribution_) throw std::logic_error("restoreDistributedState without a distribution");
    distribution_->restoreState(state, fluid_.size());
    totalFluid_ = sumOverProcesses(double(ownedCount()));
}

// The regions are re-cut at the sort steps, weighted by each particle's pairs in the last search.
void Simulation::migrateParticles() {
    const bool recut = settings_.sortEvery > 0 && steps_ % settings_.sortEvery == 0;
    if (recut) {
        // Every particle in the store is this process's here (the halo was dropped), including those the
        // emitters added since the last exchange, which ownedCount() does not count yet.
        const std::size_t n = fluid_.size();
        const float* pairs = pairs_->data();
        workWeights_.resize(n);
        for (std::size_t i = 0; i < n; ++i) workWeights_[i] = double(pairs[i]);
    }
    distribution_->migrate(fluid_, recut ? &workWeights_ : nullptr);
    totalFluid_ = sumOverProcesses(double(ownedCount()));
}

void Simulation::sortParticles() {
    mortonOrder(gridSpec_, x_->data(), fluid_.size(), sortOrder_, sortKeys_);
    fluid_.permute(sortOrder_);
}

void Simulation::buildBoundaryGrid() {
    boundaryGrid_.build(gridSpec_, boundary_.get<Vec3>("x").data(), boundary_.size(), /*markBlocks=*/true);
}

void Simulation::refreshMovingBoundary() {
    const std::size_t nb = boundary_.size();
    const Vec3* xb = boundary_.get<Vec3>("x").data();
    buildBoundaryGrid();
    // ψ changes for the moving samples and for static samples within one support radius of them
    // (a propeller next to the floor); the rest of the walls keep theirs.
    Aabb reach;
    bool any = false;
    for (std::size_t b = movingBoundaryBegin_; b < nb; ++b) {
        const Vec3d p = xb[b].cast<double>();
        if (any) reach.extend(Aabb{p, p}); else reach = Aabb{p, p}, any = true;
    }
    volumeSubset_.clear();
    if (!any) return;
    reach = reach.expanded(settings_.supportRadius());
    for (std::size_t b = 0; b < nb; ++b)
        if (b >= movingBoundaryBegin_ || reach.contains(xb[b].cast<double>())) volumeSubset_.push_back(Index(b));
    computeBoundaryVolumes(boundary_, boundaryGrid_, kernel_, volumeSubset_.data(), volumeSubset_.size());
}

void Simulation::updateNeighborhoods() {
    const Real h = kernel_.supportRadius();
    if (boundaryMoved_) {
        refreshMovingBoundary();
        boundaryMoved_ = false;
    }
    fluidGrid_.build(gridSpec_, x_->data(), fluid_.size());
    // The searches also sum the kernel for the densities (computeDensities combines them).
    // The owned particles are searched for among all (with a distribution, the halo follows them).
    const std::size_t owned = ownedCount();
    findNeighbors(x_->data(), owned, fluidGrid_, h, true, &kernel_, fluidNeighbors_, nullptr,
                  fluidKernelSum_->data(), storeKernelValues_);
    findNeighbors(x_->data(), owned, boundaryGrid_, h, false, &kernel_, boundaryNeighbors_,
                  boundary_.get<Real>("volume").data(), boundaryKernelSum_->data(), storeKernelValues_);
    if (pairs_) {  // distributed: the work of each particle's passes, for the next re-cut
        float* pairs = pairs_->data();
        forEachParticle(owned, [&](std::size_t i) { pairs[i] = float(1 + fluidNeighbors_.count(i) + boundaryNeighbors_.count(i)); });
    }
}

void Simulation::computeDensities() {
    // ρ_i = m (W_ii + Σ_j W_ij) + ρ0 Σ_b ψ_b W_ib; the sums were taken by the neighbor search.
    Real* rho = density_->data();
    const Real* fluidSum = fluidKernelSum_->data();
    const Real* boundarySum = boundaryKernelSum_->data();
    const Real m = mass_, rho0 = restDensity(), w0 = kernel_.W0();
    forEachParticle(ownedCount(), [&](std::size_t i) { rho[i] = m * (w0 + fluidSum[i]) + rho0 * boundarySum[i]; });
}

void Simulation::computeTimeStep(double untilTime) {
    const Vec3* x = x_->data();
    const Vec3* v = v_->data();
    const Vec3* a = a_->data();
    const Real dtPrev = Real(dt_);
    // A lone particle outside the domain has left the scene (over an open tank's walls or through one; the guard
    // counts it, or stops a closed scene) and interacts with nothing. Following it as it falls on would shrink the
    // step for the rest of the run (measured: one particle through a propeller basin's floor at t = 5.5 s took the
    // step from 4 ms to 0.3 ms by t = 9.5 s). Fluid outside with neighbors is still fluid, and is followed.
    const Aabb& domain = settings_.domain;
    const double vmax2 = maxOverProcesses(reducer_.max(ownedCount(), 0.0, [&](std::size_t i) {
        const bool gone = fluidNeighbors_.count(i) == 0 && boundaryNeighbors_.count(i) == 0 &&
                          !domain.contains(x[i].cast<double>());
        return gone ? 0.0 : double((v[i] + dtPrev * a[i]).squaredNorm());
    }));
    // Walls and velocity-driven bodies move the fluid at their own speed: the step must follow the fastest
    // such boundary sample too (a lid, a blade tip), or a blade sweeps through particle spacings in one step.
    const double bmax2 = std::max(staticBoundarySpeed2_, drivenBoundarySpeed_ * drivenBoundarySpeed_);
    const double vmax = std::sqrt(std::max(vmax2, bmax2));
    double dt = stableStep(vmax);
    // Land exactly on the next frame time without leaving a sliver of a step behind.
    const double remaining = untilTime - time_;
    if (remaining > 0) {
        if (remaining <= dt)
            dt = remaining;
        else if (remaining < 2 * dt)
            dt = 0.5 * remaining;
    }
    dt_ = dt;
    report_.dt = dt;
    report_.maxSpeed = vmax;
}

void Simulation::integrateVelocities() {
    Vec3* v = v_->data();
    Vec3* a = a_->data();
    const Real dt = Real(dt_);
    forEachParticle(ownedCount(), [&](std::size_t i) {
        v[i] += dt * a[i];
        a[i].setZero();
    });
}

void Simulation::integratePositions() {
    Vec3* x = x_->data();
    const Vec3* v = v_->data();
    const Real dt = Real(dt_);
    forEachParticle(ownedCount(), [&](std::size_t i) { x[i] += dt * v[i]; });
}

OperatorContext Simulation::operators() const {
    const Real h = kernel_.supportRadius();
    return OperatorContext{fluidNeighbors_,
                           boundaryNeighbors_,
                           x_->data(),
                           density_->data(),
                           mass_,
                           boundary_.get<Vec3>("x").data(),
                           boundary_.get<Real>("volume").data(),
                           restDensity(),
                           h * h,
                           wallGhosts_};
}

Diagnostics Simulation::diagnostics() {
    Diagnostics d;
    const std::size_t n = ownedCount();
    const Vec3* x = x_->data();
    const Vec3* v = v_->data();
    const Real* rho = density_->data();
    const double m = mass_;
    const Vec3d g = gravity_;
    const Aabb dom = settings_.domain;
    // Each sum over this process's particles in fixed chunks, then over the processes in a fixed order.
    double sums[7];
    sums[0] = reducer_.sum(n, [&](std::size_t i) { return 0.5 * m * v[i].cast<double>().squaredNorm(); });
    sums[1] = reducer_.sum(n, [&](std::size_t i) { return -m * g.dot(x[i].cast<double>()); });
    for (int a = 0; a < 3; ++a) sums[2 + a] = reducer_.sum(n, [&](std::size_t i) { return m * double(v[i][a]); });
    sums[5] = reducer_.sum(n, [&](std::size_t i) { return (x[i].allFinite() && v[i].allFinite()) ? 0.0 : 1.0; });
    sums[6] = reducer_.sum(n, [&](std::size_t i) { return dom.contains(x[i].cast<double>()) ? 0.0 : 1.0; });
    sumOverProcesses(sums, 7);
    d.kineticEnergy = sums[0];
    d.potentialEnergy = sums[1];
    for (int a = 0; a < 3; ++a) d.linearMomentum[a] = sums[2 + a];
    d.nonFinite = std::size_t(sums[5]);
    d.outsideDomain = std::size_t(sums[6]);
    d.maxSpeed = std::sqrt(maxOverProcesses(reducer_.max(n, 0.0, [&](std::size_t i) { return double(v[i].squaredNorm()); })));
    const double rho0 = settings_.restDensity;
    d.maxDensityErrorPercent =
        100.0 * maxOverProcesses(reducer_.max(n, 0.0, [&](std::size_t i) { return (double(rho[i]) - rho0) / rho0; }));
    return d;
}

SimulationState Simulation::saveState() const {
    SimulationState s;
    s.time = time_;
    s.dt = dt_;
    s.steps = steps_;
    s.emitted = emitted_;
    s.removed = removed_;
    s.boundaryMoved = boundaryMoved_;
    s.divergenceDt = dfsph_.divergenceStep();
    s.boundaryWork = boundaryWork_;
    s.lastStep = report_;
    return s;
}

void Simulation::restoreState(const SimulationState& s) {
    if (!initialized_) throw std::logic_error("restoreState before initialize");
    time_ = s.time;
    dt_ = s.dt;
    steps_ = s.steps;
    emitted_ = s.emitted;
    removed_ = s.removed;
    boundaryMoved_ = s.boundaryMoved;
    dfsph_.setDivergenceStep(s.divergenceDt);
    boundaryWork_ = s.boundaryWork;
    report_ = s.lastStep;
    // ψ came back with the boundary fields; the grid is a function of the positions alone.
    buildBoundaryGrid();
}

std::size_t Simulation::pendingMemoryBytes(std::size_t fluidParticlesAtPeak) const {
    const double now = double(fluid_.size()), peak = std::max(now, double(fluidParticlesAtPeak));
    const double pairsPerParticle = dimension() == 3 ? 28.0 : 10.0;
    const double bytesPerPair = (storeKernelValues_ ? 3 : 2) * 4.0;
    const double slack = 1.1;  // the search's growth margin (fluid/neighborhood.cpp)
    const double listBytesPerParticle = pairsPerParticle * bytesPerPair * slack + 2 * 2 * sizeof(Index);  // + start, count
    const double gridBytesPerParticle = 2 * sizeof(Index) + 3 * sizeof(Real);
    const bool searched = fluidNeighbors_.totalPairs() > 0;
    double bytes = (searched ? peak - now : peak) * (listBytesPerParticle + gridBytesPerParticle);
    if (fluidGrid_.memoryBytes() == 0) bytes += double(gridSpec_.cellCount() + 1) * sizeof(Index);
    // The fields of particles still to come; their reserved capacity is allocated but not yet resident.
    if (now > 0 && peak > now) bytes += double(fluid_.memoryBytes()) / double(fluid_.capacity()) * (peak - now);
    return std::size_t(bytes);
}

Simulation::MemoryBreakdown Simulation::memoryBreakdown() const {
    MemoryBreakdown m;
    m.fluidFields = fluid_.memoryBytes();
    m.boundaryFields = boundary_.memoryBytes();
    m.grids = fluidGrid_.memoryBytes() + boundaryGrid_.memoryBytes();
    m.neighborLists = fluidNeighbors_.memoryBytes() + boundaryNeighbors_.memoryBytes();
    m.other = sortOrder_.capacity() * sizeof(Index) + sortKeys_.capacity() * sizeof(std::uint64_t) +
              volumeSubset_.capacity() * sizeof(Index) + (reactions_ ? reactions_->memoryBytes() : 0);
    return m;
}

}  // namespace swirl
