// An effect is one optional piece of physics or bookkeeping that a scene names (gravity, XSPH,
// micropolar, vorticity confinement, viscosity, rigid coupling, ...). The simulation asks each effect
// which stages it joins and schedules exactly those; an effect that the scene does not name is never
// constructed, so it registers no field and runs no loop.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace swirl {

// An effect's power on the fluid in one step, W (W/m in 2D): from outside (a lid, a torque) and the physical
// dissipation (Simulation::addExternalPower, addPhysicalPower). Summed chunk by chunk like ChunkReducer<double>.
struct PowerSums {
    double external = 0, physical = 0;
    PowerSums& operator+=(const PowerSums& o) {
        external += o.external;
        physical += o.physical;
        return *this;
    }
};

class Simulation;

enum class StageHook : unsigned {  // in the order Simulation::step runs them
    None = 0,
    BeforeNeighborhood = 1u << 0,  // move boundaries, emit particles (before the search sees them)
    AfterNeighborhood = 1u << 1,   // after the neighbor search, before the densities (wall ghosts)
    Factors = 1u << 6,             // compute the DFSPH factors α_i in the effect's own pass over the neighbours,
                                   // with its sums (micropolar): one pass instead of two; at most one effect
    Accelerations = 1u << 2,       // add non-pressure accelerations to "a"
    BeforePressure = 1u << 3,      // act on the predicted v* = v + Δt a before the density solve (XSPH smooths
                                   // v*; micropolar integrates ω and applies its bounded transfer)
    AfterPressure = 1u << 4,       // after the density solve, before x += Δt v (coupling forces)
    AfterStep = 1u << 5,           // after x += Δt v (rigid bodies advance, counters)
};
inline StageHook operator|(StageHook a, StageHook b) { return StageHook(unsigned(a) | unsigned(b)); }
inline bool has(StageHook set, StageHook h) { return (unsigned(set) & unsigned(h)) != 0; }

class Effect {
public:
    virtual ~Effect() = default;
    // The name of the effect's timed stage, e.g. "xsph".
    virtual std::string name() const = 0;
    virtual StageHook hooks() const = 0;
    // The largest diffusivity (m²/s) the effect integrates explicitly (ν of ν Δv, ζ/Θ of ζ Δω/Θ), which
    // bounds the time step (TimeStepSettings::viscousFactor); 0 for effects without diffusion.
    virtual double diffusivity() const { return 0.0; }
    // Called once before the first step: register fields, size buffers.
    virtual void attach(Simulation&) {}

    virtual void beforeNeighborhood(Simulation&) {}
    virtual void afterNeighborhood(Simulation&) {}
    // With StageHook::Factors: fill the pressure solver's factor field (DfsphSolver::factor, from
    // DfsphSolver::factorFromSums) for every owned particle, instead of DfsphSolver::computeFactors.
    virtual void computeFactors(Simulation&) {}
    virtual void addAccelerations(Simulation&) {}
    virtual void beforePressure(Simulation&) {}
    virtual void afterPressure(Simulation&) {}
    virtual void afterStep(Simulation&) {}

    // State that lives outside the particle fields and that the next step reads (an emitter's distance
    // travelled, a rigid body's pose), for checkpoints: a flat list of numbers that restoreState takes back
    // after attach(), on the same scene, so that the run continues bit for bit. Effects without such state
    // keep the defaults. (Doubles hold every value exactly: doubles, floats and counts below 2^53.)
    virtual std::vector<double> saveState() const { return {}; }
    // Throws std::invalid_argument when `state` does not have the shape saveState gives.
    virtual void restoreState(const std::vector<double>& state) {
        if (!state.empty()) throw std::invalid_argument(name() + ": unexpected saved state");
    }
};

}  // namespace swirl
