// The fluid simulation: particle stores, neighborhoods, the DFSPH solver and the effects a scene names.
// simulation.cpp holds the step pipeline.
#pragma once

#include "fluid/boundary.h"
#include "fluid/boundary_reactions.h"
#include "fluid/dfsph.h"
#include "fluid/distribution.h"
#include "fluid/effect.h"
#include "fluid/kernel.h"
#include "fluid/neighborhood.h"
#include "fluid/parallel.h"
#include "fluid/particle_store.h"
#include "fluid/settings.h"
#include "fluid/sph_operators.h"
#include "fluid/stage_timer.h"

#include <memory>
#include <vector>

namespace swirl {

struct StepReport {
    double dt = 0;                        // s
    int pressureIterations = 0;           // constant-density solve
    int divergenceIterations = 0;
    double densityErrorPercent = 0;       // achieved mean density error
    double divergenceErrorPercent = 0;    // achieved mean divergence error
    bool pressureCapped = false;          // hit maxIterations above tolerance
    bool divergenceCapped = false;
    bool pressureFellBack = false;        // the density solve's CG diverged; Jacobi finished it
    bool divergenceFellBack = false;      // the same for the divergence solve
    // Fluid particles whose existing compression the density solve removed only in part, the rest left for the
    // next steps (PressureSolverSettings::compressionCorrectionSpeed).
    std::size_t limitedCompressions = 0;
    double maxSpeed = 0;                  // m/s, used for the CFL step
};

struct Diagnostics {
    double kineticEnergy = 0;    // J (J/m in 2D)
    double potentialEnergy = 0;  // J, −Σ m g·x (zero without gravity)
    Vec3d linearMomentum{0, 0, 0};  // kg m/s
    double maxSpeed = 0;
    std::size_t nonFinite = 0;       // particles with NaN/Inf position or velocity
    std::size_t outsideDomain = 0;   // particles outside settings().domain
    double maxDensityErrorPercent = 0;  // max over particles of (ρ − ρ0)/ρ0
};

// What the next step reads besides the particle fields and the effects' own state (Effect::saveState),
// for checkpoints: restoring it after initialize(), with the persistent fields of both stores copied back,
// continues the run bit for bit (the sort cadence follows `steps`, the CFL estimate the last Δt).
struct SimulationState {
    double time = 0;                       // s
    double dt = 0;                         // Δt of the last step, s
    long steps = 0;
    std::size_t emitted = 0, removed = 0;  // emitter and sink counters
    bool boundaryMoved = false;            // the moving samples were re-placed after the last search
    double divergenceDt = 0;               // Δt the last divergence solve applied its κ over, s
    double boundaryWork = 0;               // J, see Simulation::boundaryWork
    StepReport lastStep;
};


class Simulation {
public:
    explicit Simulation(const FluidSettings& settings);
    ~Simulation();

    // Scene assembly, before initialize().
    void addFluidParticles(const std::vector<Vec3>& x, const std::vector<Vec3>& v);
    // Boundary samples with their velocities (m/s; a sliding lid), zero if `v` is empty. Returns the index
    // of the first one. `moving` samples (rigid bodies that the coupling layer re-places every step) come
    // after all static ones.
    std::size_t addBoundaryParticles(const std::vector<Vec3>& x, const std::vector<Vec3>& v = {},
                                     bool moving = false);
    void addEffect(std::unique_ptr<Effect> effect);
    // Boundary volumes, effect fields, the pipeline and the first neighbor search.
    void initialize();

    // One DFSPH step. The step never goes past `untilTime` (s), so frames land on their times.
    void step(double untilTime = 1e300);

    // Access for effects, exporters and tests.
    const FluidSettings& settings() const { return settings_; }
    int dimension() const { return settings_.dimension; }
    const CubicSplineKernel& kernel() const { return kernel_; }
    ParticleStore& fluid() { return fluid_; }
    const ParticleStore& fluid() const { return fluid_; }
    ParticleStore& boundary() { return boundary_; }
    const ParticleStore& boundary() const { return boundary_; }
    const NeighborList& fluidNeighbors() const { return fluidNeighbors_; }
    const NeighborList& boundaryNeighbors() const { return boundaryNeighbors_; }
    Real particleMass() const { return mass_; }         // m = ρ0 V, kg
    Real particleVolume() const { return volume_; }     // V ≈ (2r)^d (lattice-calibrated, see constructor), m³
    Real restDensity() const { return Real(settings_.restDensity); }
    double time() const { return time_; }
    double dt() const { return dt_; }
    // The longest step the explicit diffusion of the named effects allows, C_ν (2r)²/D (s); infinity when no
    // effect diffuses. Δt_max and this together cap the CFL step.
    double diffusionStepLimit() const { return diffusionStep_; }
    // The step for a fastest speed (m/s): the CFL step λ · 0.4 · 2r / speed within [Δt_min, min(Δt_max, the
    // diffusion limit)] (Δt_min wins when the limit is below it); the longest allowed step for speed 0.
    double stableStep(double maxSpeed) const;
    long stepCount() const { return steps_; }
    const StepReport& lastStep() const { return report_; }
    StageTimer& timer() { return timer_; }
    const StageTimer& timer() const { return timer_; }
    ChunkReducer<double>& reducer() { return reducer_; }
    const std::vector<std::unique_ptr<Effect>>& effects() const { return effects_; }
    // The first effect of type E, or null when the scene does not name one.
    template <class E>
    E* findEffect() const {
        for (const auto& e : effects_)
            if (auto* p = dynamic_cast<E*>(e.get())) return p;
        return nullptr;
    }
    // Gravity vector if a gravity effect is present (for potential energy), else zero.
    Vec3d gravity() const { return gravity_; }
    void setGravity(const Vec3d& g) { gravity_ = g; }
    // An effect that smooths with W asks for it in attach(): the neighbor lists then keep W_ij per pair
    // (4 bytes a pair), which the search computes anyway for the densities.
    void requestKernelValues() { storeKernelValues_ = true; }

    // Emitters and sinks (BeforeNeighborhood stage only: the neighbor lists are rebuilt right after).
    // New particles get x, v and every other field's initial value (density ρ0, no pressure, ω = 0).
    // Distributed, both are collective: every process emits the same layer (one of them adds it) and removes its own
    // flagged particles (none, maybe), so the counters and the exchanged energy are the same everywhere.
    void emitFluidParticles(const Vec3* x, const Vec3* v, std::size_t n);
    // Removes the fluid particles flagged in `remove` (one flag per particle).
    void removeFluidParticles(const std::uint8_t* remove);
    void reserveFluidParticles(std::size_t n) { fluid_.reserve(n); }
    std::size_t emittedParticles() const { return emitted_; }
    std::size_t removedParticles() const { return removed_; }

    // The moving boundary particles were re-placed: the next search rebuilds the boundary grid and
    // recomputes ψ for them and for the static samples within reach of them.
    void boundaryMoved() { boundaryMoved_ = true; }
    // m/s: the fastest moving boundary sample whose velocity is imposed (a motor's blade tip, a kinematic
    // body), set by the coupling before each step so that the CFL step follows it.
    void setDrivenBoundarySpeed(double speed) { drivenBoundarySpeed_ = speed; }
    // U_c, m/s (PressureSolverSettings::compressionCorrectionSpeed): set by a scene once it knows its speed
    // scale, which needs the built simulation; takes effect from the next step.
    void setCompressionCorrectionSpeed(double speed) { settings_.pressure.compressionCorrectionSpeed = speed; }
    // J (J/m in 2D): the work moving bodies did on the fluid in the last step, −Σ (F·V + τ·Ω) Δt with F, τ the
    // fluid's force and torque on each body (reported by the coupling after the density solve; 0 without
    // bodies). The bounded micropolar mode keeps it out of the dissipation it may give back.
    void setBoundaryWork(double joules) { boundaryWork_ = joules; }
    double boundaryWork() const { return boundaryWork_; }
    // J (J/m in 2D): kinetic + potential energy of the particles emitted less that of the particles sunk in
    // this step so far (emitters and sinks act before the neighbor search).
    double exchangedEnergy() const { return exchangedEnergy_; }
    // Energy (J) and power (W) that sliding walls (lids) gave the fluid in this step through XSPH and ν Δv, which
    // those effects report when an effect asked for the accounting (the bounded micropolar mode).
    void addExchangedEnergy(double joules) { exchangedEnergy_ += joules; }
    void addExternalPower(double watts) { externalPower_ += watts; }
    double externalPower() const { return externalPower_; }
    // Power (W, W/m in 2D; ≤ 0 in practice) of the scene's physical dissipation in this step, which the viscous
    // effects report when an effect asked for the accounting: ν Δv inside the fluid and against walls and bodies
    // (laplacianDissipation), ζ Δω. The bounded micropolar mode gives back numerical dissipation only, not this.
    void addPhysicalPower(double watts) { physicalPower_ += watts; }
    double physicalPower() const { return physicalPower_; }
    // Both, summed over this process's particles by an effect (in its own pass, ChunkReducer<PowerSums>), then
    // over the processes.
    void addPowers(const PowerSums& p) {
        double v[2] = {p.external, p.physical};
        sumOverProcesses(v, 2);
        externalPower_ += v[0];
        physicalPower_ += v[1];
    }
    void requestEnergyAccounting() { energyAccounting_ = true; }
    bool energyAccounting() const { return energyAccounting_; }
    // Static boundary samples with a velocity (a lid) exist.
    bool hasSlidingWalls() const { return staticBoundarySpeed2_ > 0; }
    // What the next search does first after boundaryMoved(): the boundary grid and ψ of the moving samples
    // and the walls within h of them. Public for benchmarks; step() calls it as its own stage.
    void refreshMovingBoundary();
    std::size_t movingBoundaryBegin() const { return movingBoundaryBegin_; }
    // Per-body sums of the fluid's forces on boundary particles (rigid coupling only; null otherwise).
    void enableBoundaryReactions(std::vector<std::int32_t> bodyOf, int bodyCount);
    BoundaryReactions* boundaryReactions() { return reactions_.get(); }
    DfsphSolver& pressureSolver() { return dfsph_; }
    const DfsphSolver& pressureSolver() const { return dfsph_; }
    // No-slip wall ghosts (set by effects.no_slip_walls in attach; null otherwise): the viscous operators
    // include them (OperatorContext::ghosts).
    void setWallGhosts(const WallGhosts* ghosts) { wallGhosts_ = ghosts; }
    const WallGhosts* wallGhosts() const { return wallGhosts_; }

    // Sharing the fluid with other processes (fluid/distribution.h), set before initialize(); null: alone.
    // initialize() refuses, by name, an effect not known to refresh the halo fields it reads (today every effect
    // is known).
    void setDistribution(Distribution* distribution);
    // The persistent field of each particle's pairs in its last search, which the re-cuts balance (distributed only).
    static constexpr const char* kPairsField = "distributed.pairs";
    // After a checkpoint's particles are restored into the fluid store (this process's owned ones): the distribution's
    // own state, as Distribution::saveState gave it (collective).
    void restoreDistributedState(const std::vector<std::uint64_t>& state);
    const Distribution* distribution() const { return distribution_; }
    // The particles this process steps: [0, ownedCount()) of fluid(); the rest is the halo (all when alone).
    std::size_t ownedCount() const { return distribution_ ? distribution_->ownedCount() : fluid_.size(); }
    // Fluid particles over all processes (fluid().size() when alone), counted at the step's exchange.
    double totalFluidCount() const { return distribution_ ? totalFluid_ : double(fluid_.size()); }
    // Sums and maxima of per-process values over all processes (the value itself when alone).
    double sumOverProcesses(double value) const {
        if (distribution_) distribution_->sum(&value, 1);
        return value;
    }
    void sumOverProcesses(double* values, int count) const {
        if (distribution_) distribution_->sum(values, count);
    }
    // Two arrays of vectors (a force and a moment per body) summed over processes in one reduction, packed through
    // `packed` (nothing when alone).
    void sumOverProcesses(std::vector<Vec3d>& a, std::vector<Vec3d>& b, std::vector<double>& packed) const;
    double maxOverProcesses(double value) const { return distribution_ ? distribution_->max(value) : value; }
    // Before a pass reads field values of neighbours j: the halo's copies from their owners (nothing when alone).
    template <class T>
    void refreshHalo(T* values) {
        if (distribution_) distribution_->refreshHalo(static_cast<void*>(values), sizeof(T));
    }

    // Neighbor search (with the kernel sums) and densities for the current positions (also called by
    // tests; computeDensities needs the sums of the last updateNeighborhoods).
    void updateNeighborhoods();
    void computeDensities();

    // The arrays the SPH operators of fluid/sph_operators.h read, for the current neighborhoods.
    OperatorContext operators() const;

    Diagnostics diagnostics();
    // Bytes allocated (capacity, not only what is used) by the particle fields, the two search grids, the
    // neighbor lists and the rest (sort order and keys, subsets, body reactions); memoryBytes() is their sum.
    struct MemoryBreakdown {
        std::size_t fluidFields = 0, boundaryFields = 0, grids = 0, neighborLists = 0, other = 0;
        std::size_t total() const { return fluidFields + boundaryFields + grids + neighborLists + other; }
    };
    MemoryBreakdown memoryBreakdown() const;
    std::size_t memoryBytes() const { return memoryBreakdown().total(); }
    // Bytes the run will still allocate and touch when it holds `fluidParticlesAtPeak` fluid particles (more
    // than now where an emitter adds them): the neighbor lists and the fluid grid if no search has run yet
    // (pairs per fluid particle as measured on the shipped scenes, 28 in 3D and 10 in 2D, 8 or 12 B each with
    // the kernel values stored, plus the buffers' slack), and the fields of the particles still to come. With
    // the resident memory of the process before the run this is the pre-run estimate (app/run/run_limits.h).
    std::size_t pendingMemoryBytes(std::size_t fluidParticlesAtPeak) const;

    // Checkpoints. restoreState goes after initialize() and after the persistent fields of fluid() and
    // boundary() were copied back (fluid().resize first when the count changed); it rebuilds the boundary
    // grid for the restored positions. The neighbor lists need nothing: every step searches anew.
    SimulationState saveState() const;
    void restoreState(const SimulationState& state);

private:
    // The walls' and bodies' samples into boundaryGrid_, with their occupied blocks marked (most fluid particles
    // have no sample within reach and skip the boundary search on that mark).
    void buildBoundaryGrid();
    void computeTimeStep(double untilTime);
    double particleEnergy(const Vec3& x, const Vec3& v) const;  // m (½|v|² − g·x), J
    void integrateVelocities();
    void integratePositions();
    void sortParticles();
    void migrateParticles();
    void refuseWhatCannotRunDistributed() const;
    template <class F>
    void stage(StageTimer::Id id, F&& f) {
        timer_.time(id, f);
    }

    FluidSettings settings_;
    CubicSplineKernel kernel_;
    Real mass_ = 0, volume_ = 0;

    ParticleStore fluid_;
    ParticleStore boundary_;
    Field<Vec3>* x_ = nullptr;
    Field<Vec3>* v_ = nullptr;
    Field<Vec3>* a_ = nullptr;
    Field<Real>* density_ = nullptr;
    Field<Real>* fluidKernelSum_ = nullptr;     // scratch: Σ_j W_ij, from the neighbor search
    Field<Real>* boundaryKernelSum_ = nullptr;  // scratch: Σ_b ψ_b W_ib

    static constexpr double kCellFraction = 1.0;  // grid cell edge / support radius
    GridSpec gridSpec_;
    CellGrid fluidGrid_, boundaryGrid_;
    NeighborList fluidNeighbors_, boundaryNeighbors_;
    std::vector<Index> sortOrder_;
    std::vector<std::uint64_t> sortKeys_;

    DfsphSolver dfsph_;
    std::vector<std::unique_ptr<Effect>> effects_;
    struct Scheduled {
        Effect* effect;
        StageTimer::Id stage;
    };
    std::vector<Scheduled> beforeNeighborhood_, afterNeighborhood_, accelerations_, beforePressure_, afterPressure_, afterStep_;
    Effect* factorsEffect_ = nullptr;  // the effect that computes the DFSPH factors in its own pass (StageHook::Factors)
    std::unique_ptr<BoundaryReactions> reactions_;
    const WallGhosts* wallGhosts_ = nullptr;
    Distribution* distribution_ = nullptr;
    double totalFluid_ = 0;
    std::vector<double> workWeights_;  // per owned particle at re-cut steps: its pairs
    Field<float>* pairs_ = nullptr;    // distributed only: 1 + each particle's pairs in its last search

    StageTimer timer_;
    struct {
        StageTimer::Id exchange, sort, boundaryRefresh, neighborhood, densities, factors, divergence, timeStep, integrateVelocities,
            pressure, integratePositions;
    } stages_{};
    ChunkReducer<double> reducer_;

    Vec3d gravity_{0, 0, 0};
    bool storeKernelValues_ = false;
    std::size_t movingBoundaryBegin_ = std::size_t(-1);  // boundary particles from here on move
    bool boundaryMoved_ = false;
    double staticBoundarySpeed2_ = 0;  // m²/s², the fastest static sample (a lid), for the CFL step
    double drivenBoundarySpeed_ = 0;   // m/s, see setDrivenBoundarySpeed
    double boundaryWork_ = 0;          // J, see setBoundaryWork
    double exchangedEnergy_ = 0;       // J, see exchangedEnergy
    double externalPower_ = 0;         // W, see addExternalPower
    double physicalPower_ = 0;         // W, see addPhysicalPower
    bool energyAccounting_ = false;
    double diffusionStep_ = 0;         // s, the explicit-diffusion limit C_ν (2r)²/D (∞ without diffusion)
    std::vector<Index> volumeSubset_;  // boundary particles whose ψ a move can change (reused)
    std::size_t emitted_ = 0, removed_ = 0;
    double time_ = 0;
    double dt_ = 0;
    long steps_ = 0;
    bool initialized_ = false;
    StepReport report_;
};

}  // namespace swirl
