#include "fluid/effects/micropolar.h"

#include "fluid/effects/micropolar_pairs.h"

#include "fluid/dfsph.h"

#include "fluid/simulation.h"
#include "fluid/sph_operators.h"

#include <cmath>
#include <stdexcept>

namespace swirl {

// The three neighbor sums of one particle, micropolar_pairs.h's with the masses applied:
//   linear  symmetric: Σ m_j (ω_i/ρ_i² + ω_j/ρ_j²) × ∇W_ij; difference: Σ V_j (ω_i − ω_j) × ∇W_ij
//   curl    Σ m_j (v_i − v_j) × ∇W_ij
//   smooth  Σ ½ m (1/ρ_i + 1/ρ_j)(ω_j − ω_i) W_ij
// and the fluid pairs' Σ ∇W_ij and Σ |∇W_ij|² for the DFSPH factor (no mass).
struct Micropolar::PairSums : MicropolarFluidSums {};

// The arrays and constants of one pair pass, looked up once.
struct Micropolar::Context {
    const NeighborList& fn;
    const NeighborList& bn;
    const Vec3 *x, *v, *w, *xb, *vb, *wb;
    const Real *invRho, *psi;
    const WallGhosts* ghosts;
    Real m, rho0, transfer;
    std::size_t movingBegin;  // boundary samples from here on belong to moving bodies
};

// m (½|v|² − g·x + ½ Θ |ω|²) of one particle, J.
static double particleEnergy(double m, double theta, const Vec3d& g, const Vec3& x, const Vec3& v, const Vec3& w) {
    return m * (0.5 * v.cast<double>().squaredNorm() - g.dot(x.cast<double>()) + 0.5 * theta * w.cast<double>().squaredNorm());
}

void Micropolar::attach(Simulation& sim) {
    omega_ = &sim.fluid().add<Vec3>("micropolar.omega", Vec3::Zero());
    alpha_ = &sim.fluid().addScratch<Vec3>("micropolar.alpha", Vec3::Zero());
    inverseDensity_ = &sim.fluid().addScratch<Real>("micropolar.inverse_density", Real(0));
    if (s_.mode == MicropolarMode::Bounded) {
        transferLinear_ = &sim.fluid().addScratch<Vec3>("micropolar.transfer_linear", Vec3::Zero());
        transferAngular_ = &sim.fluid().addScratch<Vec3>("micropolar.transfer_angular", Vec3::Zero());
        if (const BoundaryReactions* r = sim.boundaryReactions()) transferReactions_.configure(r->bodies(), r->bodyCount());
        sim.requestEnergyAccounting();
    }
    // Angular velocity of boundary particles: zero for static walls, set by the coupling layer for bodies.
    sim.boundary().add<Vec3>("omega", Vec3::Zero());
    if (s_.omegaSmoothing != 0) sim.requestKernelValues();
}

template <bool Smoothing, MicropolarCurl Curl>
Micropolar::PairSums Micropolar::fluidPairSums(const Context& c, std::size_t i) const {
    const MicropolarPairInput in{c.x, c.v, c.w, c.invRho, c.fn.begin(i), c.fn.gradFactors(i),
                                 Smoothing ? c.fn.kernelValues(i) : nullptr, c.fn.count(i)};
    PairSums s;
    static_cast<MicropolarFluidSums&>(s) = micropolarFluidPairSums<Smoothing, Curl == MicropolarCurl::Symmetric, true>(in, i);
    s.linear *= c.m;
    s.curl *= c.m;
    s.smooth *= Real(0.5) * c.m;
    return s;
}

// Wall and body samples: mass ψ_b ρ0, density ρ0, their own v_b and Ω_b. Bodies receive the opposite of the
// linear transfer force (through `transferSink`, which bounded mode scales by s). The spin their velocity gives
// the fluid through the curl is not handed back as a torque: explicitly, that torque (ν_t m |∇×v| per
// neighbor, 125 N m/m on a 60 RPM paddle at ν_t = 0.3 against 1.5 N m/m of pressure torque, measured) makes
// the motor pump 50 times the classical work into the fluid (docs/micropolar.md, section 5).
void Micropolar::boundaryPairSums(const Context& c, std::size_t i, PairSums& s, BoundaryReactions* transferSink) const {
    const Index count = c.bn.count(i);
    if (count == 0) return;  // most particles: nothing near a wall, nothing to load
    const Vec3 xi = c.x[i], vi = c.v[i], wi = c.w[i];
    const Vec3 wri = wi * (c.invRho[i] * c.invRho[i]);
    const Real rho0 = c.rho0, invRho0Sq = Real(1) / (rho0 * rho0);
    const double reactionScale = double(c.m) * double(rho0 * c.transfer);
    const bool smoothing = s_.omegaSmoothing != 0;
    const Index* nb = c.bn.begin(i);
    const Real* fb = c.bn.gradFactors(i);
    for (Index n = 0; n < count; ++n) {
        const Index b = nb[n];
        // Static walls smooth ω towards their zero spin. Moving bodies are smoothed with after the explicit
        // update, implicitly with the body, which receives the opposite torque (micropolar_body_spin.h): an
        // explicit exchange is unstable for any body much lighter than the spin of the fluid around it
        // (Θ = 2 m²), and one without the torque pumped spin into the fluid for free (a 60 RPM paddle gave
        // 530 J/m of ½ Θ |ω|² in 2 s).
        if (smoothing && std::size_t(b) < c.movingBegin)
            s.smooth += (c.psi[b] * c.bn.kernelValues(i)[n]) * (c.wb[b] - wi);
        if (!s_.wallsInCurl) continue;
        if (c.ghosts && c.ghosts->replacesSample(b)) continue;  // the wall's ghosts stand in for it
        const Vec3 g = fb[n] * (xi - c.xb[b]);
        // Both forms as a contribution to `linear`, whose transfer acceleration is −ρ0 (ν + ν_t) linear
        // (symmetric) or (ν + ν_t) linear (difference).
        const Vec3 lb = s_.curl == MicropolarCurl::Symmetric ? Vec3(c.psi[b] * rho0 * (wri + c.wb[b] * invRho0Sq).cross(g))
                                                             : Vec3(c.psi[b] * (wi - c.wb[b]).cross(g));
        s.linear += lb;
        s.curl += c.psi[b] * rho0 * (vi - c.vb[b]).cross(g);
        if (transferSink && c.transfer != Real(0)) {
            const double sign = s_.curl == MicropolarCurl::Symmetric ? 1.0 : -1.0 / double(rho0);
            transferSink->add(i, b, c.xb[b], sign * reactionScale * lb.cast<double>());
        }
    }
}

// Mirrored fluid particles (mass m, their source's density): ω/ρ² mirrored like ω.
void Micropolar::ghostPairSums(const Context& c, std::size_t i, PairSums& s) const {
    if (!c.ghosts || !s_.wallsInCurl) return;
    const Vec3 xi = c.x[i], vi = c.v[i], wi = c.w[i];
    const Vec3 wri = wi * (c.invRho[i] * c.invRho[i]);
    const NeighborList& gn = c.ghosts->neighbors();
    const Index* ng = gn.begin(i);
    const Real* fg = gn.gradFactors(i);
    const Vec3* xg = c.ghosts->positions();
    const Index* src = c.ghosts->sources();
    Vec3 gl = Vec3::Zero(), gc = Vec3::Zero();
    for (Index n = 0, cnt = gn.count(i); n < cnt; ++n) {
        const Index k = ng[n], j = src[k];
        const Vec3 g = fg[n] * (xi - xg[k]);
        if (s_.curl == MicropolarCurl::Symmetric)
            gl += (wri + c.ghosts->microrotation(k, c.w[j] * (c.invRho[j] * c.invRho[j]))).cross(g);
        else
            gl += c.invRho[j] * (wi - c.ghosts->microrotation(k, c.w[j])).cross(g);
        gc += (vi - c.ghosts->velocity(k, c.v[j])).cross(g);
    }
    s.linear += c.m * gl;
    s.curl += c.m * gc;
}

// The model's pair sums of every owned particle (fluid, walls, ghosts), the transfer's accelerations and the
// ω-XSPH rate from them, and the DFSPH factors over the same fluid pairs: one pass before the divergence solve
// (StageHook::Factors). The factors' pass loads x_j and ∇W_ij anyway; one pass for both saves the model a pass
// over the neighbours (docs/performance.md, "Micropolar overhead"). The curl so reads v before the divergence
// solve, which changes v by a discrete pressure gradient, whose curl vanishes in the continuum; the other sums
// do not read v. Paper mode adds the linear transfer to "a" (zero until the accelerations stage adds the rest);
// bounded mode keeps it apart until the step size is known.
void Micropolar::computeFactors(Simulation& sim) { pairPass(sim, sim.pressureSolver().factor().data()); }

// Without `onePass`, or without a transfer (ν + ν_t = 0), the pass runs in addAccelerations instead, after the
// divergence solve, and the solver computes its own factors. Without a transfer the run is then bit-identical
// to one without the effect, as long as ω stays zero.
bool Micropolar::fusedWithFactors() const { return s_.onePass && s_.viscosity + s_.transferCoefficient != 0; }

void Micropolar::pairPass(Simulation& sim, Real* factor) {
    const std::size_t n = sim.ownedCount();
    const Real* rho = sim.fluid().get<Real>("density").data();
    // 1/ρ per particle, so that the pair loop neither divides nor loads more than ω_j and 1/ρ_j for the
    // ω_j/ρ_j² of the curl and the ½ m (1/ρ_i + 1/ρ_j) of the ω-XSPH sum (16 bytes per neighbor instead of 28).
    Real* invRho = inverseDensity_->data();
    forEachParticle(n, [&](std::size_t i) { invRho[i] = Real(1) / rho[i]; });
    // The pair sums read v_j, ω_j and 1/ρ_j. A distributed simulation's halo has this step's ω from the
    // exchange (ω changes only in beforePressure); v and 1/ρ are refreshed.
    sim.refreshHalo(invRho);
    sim.refreshHalo(sim.fluid().get<Vec3>("v").data());
    const Real m = sim.particleMass(), rho0 = sim.restDensity();
    const Real transfer = Real(s_.viscosity + s_.transferCoefficient);  // ν + ν_t
    const Context c{sim.fluidNeighbors(), sim.boundaryNeighbors(), sim.fluid().get<Vec3>("x").data(),
                    sim.fluid().get<Vec3>("v").data(), omega_->data(), sim.boundary().get<Vec3>("x").data(),
                    sim.boundary().get<Vec3>("v").data(), sim.boundary().get<Vec3>("omega").data(), invRho,
                    sim.boundary().get<Real>("volume").data(), sim.wallGhosts(), m, rho0, transfer, sim.movingBoundaryBegin()};
    // Rigid bodies feel the opposite of the linear transfer force their particles exert; in bounded mode the
    // transfer's share is collected apart and handed on scaled by s (beforePressure).
    const bool bounded = s_.mode == MicropolarMode::Bounded;
    BoundaryReactions* transferSink = sim.boundaryReactions();
    if (bounded && transferSink) {
        transferReactions_.reset(n);
        transferSink = &transferReactions_;
    }
    const bool smooth = s_.omegaSmoothing != 0;
    const bool symmetric = s_.curl == MicropolarCurl::Symmetric;
    const Real linearFactor = symmetric ? -rho0 * transfer : transfer;
    const Real invTheta = Real(1.0 / s_.microinertia);
    const Real smoothingRate = Real(s_.omegaSmoothing / sim.dt());  // η/Δt', Δt' the previous step's
    const Real V = sim.particleVolume();
    Vec3* a = sim.fluid().get<Vec3>("a").data();
    Vec3* alpha = alpha_->data();
    Vec3* at = bounded ? transferLinear_->data() : nullptr;
    Vec3* alphaT = bounded ? transferAngular_->data() : nullptr;
    forEachParticle(n, [&](std::size_t i) {
        PairSums s = symmetric ? (smooth ? fluidPairSums<true, MicropolarCurl::Symmetric>(c, i)
                                         : fluidPairSums<false, MicropolarCurl::Symmetric>(c, i))
                               : (smooth ? fluidPairSums<true, MicropolarCurl::Difference>(c, i)
                                         : fluidPairSums<false, MicropolarCurl::Difference>(c, i));
        if (factor) factor[i] = DfsphSolver::factorFromSums(V * s.gradient + boundaryGradient(c, i), (V * V) * s.gradientSquared, V);
        boundaryPairSums(c, i, s, transferSink);
        ghostPairSums(c, i, s);
        // Eq. (9) times Θ, the transfer's part; the ω-XSPH rate is added after 1/Θ.
        const Vec3 angularTransfer = transfer * ((rho0 / (rho[i] * rho[i])) * s.curl - Real(2) * c.w[i]);
        if (bounded) {
            at[i] = linearFactor * s.linear;
            alphaT[i] = invTheta * angularTransfer;
            alpha[i] = smoothingRate * s.smooth;
        } else {
            if (transfer != Real(0)) a[i] += linearFactor * s.linear;
            alpha[i] = invTheta * angularTransfer + smoothingRate * s.smooth;
        }
    });
}

// Σ_b ψ_b ∇W_ib over all of i's boundary samples (the factor's wall part).
Vec3 Micropolar::boundaryGradient(const Context& c, std::size_t i) const {
    const Vec3 xi = c.x[i];
    const Index* nb = c.bn.begin(i);
    const Real* fb = c.bn.gradFactors(i);
    Vec3 g = Vec3::Zero();
    for (Index k = 0, count = c.bn.count(i); k < count; ++k) g += (c.psi[nb[k]] * fb[k]) * (xi - c.xb[nb[k]]);
    return g;
}

// The rest of eqs. (6)–(7), where a scene sets it: ν Δv (with its reactions on bodies), ζ Δω and τ/ρ.
void Micropolar::addAccelerations(Simulation& sim) {
    if (!fusedWithFactors()) pairPass(sim, nullptr);
    const Real nu = Real(s_.viscosity), zeta = Real(s_.rotationalViscosity);
    const bool hasTorque = !s_.torque.isZero();
    if (nu == Real(0) && zeta == Real(0) && !hasTorque) return;
    const std::size_t n = sim.ownedCount();
    const Real* rho = sim.fluid().get<Real>("density").data();
    const Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Vec3* w = omega_->data();
    const Vec3* vb = sim.boundary().get<Vec3>("v").data();
    const Vec3* wb = sim.boundary().get<Vec3>("omega").data();
    const Vec3* xb = sim.boundary().get<Vec3>("x").data();
    Vec3* a = sim.fluid().get<Vec3>("a").data();
    Vec3* alpha = alpha_->data();
    const Real m = sim.particleMass();
    const Real invTheta = Real(1.0 / s_.microinertia);
    const Vec3 tau = s_.torque.cast<Real>();
    const OperatorContext ops = sim.operators();
    // The Laplacians read v_j and ρ_j after the divergence solve.
    sim.refreshHalo(sim.fluid().get<Vec3>("v").data());
    sim.refreshHalo(sim.fluid().get<Real>("density").data());
    BoundaryReactions* reactions = sim.boundaryReactions();
    // With the energy accounting on (the bounded mode asks for it, and so does outputs.energy), the same pass sums
    // the power from outside (a lid through ν Δv, the torque τ) and the physical dissipation (ν Δv's,
    // laplacianDissipation; ζ Δω's, Θ m ω · (ζ/Θ) Δω, in full).
    const bool accounting = sim.energyAccounting(), lid = sim.hasSlidingWalls();
    const std::size_t staticEnd = std::min(sim.movingBoundaryBegin(), sim.boundary().size());
    const PowerSums power = powerReducer_.sum(n, [&](std::size_t i) {
        Vec3 angularRest = Vec3::Zero();
        PowerSums p;
        if (zeta != Real(0)) {
            const Vec3 rotationalViscous = zeta * laplacian(ops, i, w, wb, GhostMirror::Microrotation);
            angularRest += rotationalViscous;
            p.physical += double(m) * double(rotationalViscous.dot(w[i]));
        }
        if (hasTorque) {
            angularRest += tau / rho[i];
            p.external += double(m) * double(tau.dot(w[i]) / rho[i]);
        }
        alpha[i] += invTheta * angularRest;
        if (nu != Real(0)) {
            a[i] += nu * laplacian(ops, i, v, vb);
            if (accounting) {
                if (lid) p.external += double(m) * double(nu) * double(laplacianWallVelocityPart(ops, i, vb, staticEnd).dot(v[i]));
                p.physical += double(m) * double(nu) * double(laplacianDissipation(ops, i, v, vb, staticEnd));
            }
            if (reactions)
                forEachLaplacianBoundaryTerm(ops, i, v, vb, [&](Index b, const Vec3& term) {
                    reactions->add(i, b, xb[b], -double(m) * double(nu) * term.cast<double>());
                });
        }
        return p;
    });
    if (accounting) sim.addPowers(power);
}

double Micropolar::fluidEnergy(Simulation& sim) const {
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    const Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Vec3* w = omega_->data();
    const double m = sim.particleMass(), theta = s_.microinertia;
    const Vec3d g = sim.gravity();
    return sim.sumOverProcesses(
        sim.reducer().sum(sim.ownedCount(), [&](std::size_t i) { return particleEnergy(m, theta, g, x[i], v[i], w[i]); }));
}

// s for this step (micropolar.h, bounded mode): the largest s ∈ [0, 1] with s A + s² B ≤ budget.
double Micropolar::transferScale(Simulation& sim) {
    const std::size_t n = sim.ownedCount();
    const Vec3* x = sim.fluid().get<Vec3>("x").data();
    const Vec3* v = sim.fluid().get<Vec3>("v").data();
    const Vec3* w = omega_->data();
    const Vec3* at = transferLinear_->data();
    const Vec3* alphaT = transferAngular_->data();
    const Vec3* alphaR = alpha_->data();
    const double m = sim.particleMass(), theta = s_.microinertia, dt = sim.dt();
    const Vec3d g = sim.gravity();
    EnergySums sums = energyReducer_.sum(n, [&](std::size_t i) {
        const Vec3d vi = v[i].cast<double>(), wi = w[i].cast<double>();
        const Vec3d ai = at[i].cast<double>(), ti = alphaT[i].cast<double>(), ri = alphaR[i].cast<double>();
        EnergySums e;
        e.energy = particleEnergy(m, theta, g, x[i], v[i], w[i]);
        e.a = m * dt * (vi.dot(ai) + theta * (wi + dt * ri).dot(ti));
        e.b = 0.5 * m * dt * dt * (ai.squaredNorm() + theta * ti.squaredNorm());
        return e;
    });
    double total[3] = {sums.energy, sums.a, sums.b};  // over the processes, when distributed
    sim.sumOverProcesses(total, 3);
    sums.energy = total[0], sums.a = total[1], sums.b = total[2];
    last_.fluidEnergy = sums.energy;
    last_.unlimited = sums.a + sums.b;
    // What the last step lost to everything but the transfer, less what earlier steps' numerics put in and the
    // transfer has not yet been denied (the debt), per unit time: a shorter step gets less.
    double budget = 0;
    if (havePrevious_) {
        const double work = sim.boundaryWork() + sim.exchangedEnergy() + (sim.externalPower() + sim.physicalPower()) * dt;
        const double lost = previousEnergy_ + previousInjected_ + work - sums.energy + debt_;
        debt_ = std::min(0.0, lost);
        budget = s_.restitution * std::max(0.0, lost) * std::min(1.0, previousDt_ > 0 ? dt / previousDt_ : 1.0);
    }
    // ΔE_t(0) = 0 ≤ budget and ΔE_t(1) > budget: the positive root of s² B + s A − budget lies in [0, 1)
    // (B ≥ 0; with B = 0, A > budget).
    double s = 1;
    if (sums.a + sums.b > budget)
        s = sums.b > 0 ? std::clamp((-sums.a + std::sqrt(sums.a * sums.a + 4 * sums.b * budget)) / (2 * sums.b), 0.0, 1.0)
                       : budget / sums.a;
    last_.scale = s;
    last_.budget = budget;
    last_.injected = s * sums.a + s * s * sums.b;
    havePrevious_ = true;
    previousEnergy_ = sums.energy;
    previousInjected_ = last_.injected;
    previousDt_ = dt;
    return s;
}

void Micropolar::beforePressure(Simulation& sim) {
    Vec3* w = omega_->data();
    const Vec3* alpha = alpha_->data();
    const Real dt = Real(sim.dt());
    const std::size_t n = sim.ownedCount();
    if (s_.mode == MicropolarMode::Paper || s_.viscosity + s_.transferCoefficient == 0) {
        forEachParticle(n, [&](std::size_t i) { w[i] += dt * alpha[i]; });
    } else {
        const Real s = Real(transferScale(sim));
        Vec3* v = sim.fluid().get<Vec3>("v").data();
        const Vec3* at = transferLinear_->data();
        const Vec3* alphaT = transferAngular_->data();
        forEachParticle(n, [&](std::size_t i) {
            v[i] += (s * dt) * at[i];
            w[i] += dt * (s * alphaT[i] + alpha[i]);
        });
        if (BoundaryReactions* r = sim.boundaryReactions()) r->addScaled(transferReactions_, double(s));
    }
    if (s_.bodySpinExchange) bodySpin_.apply(sim, w, s_.omegaSmoothing, s_.microinertia);
}

std::vector<double> Micropolar::saveState() const {
    if (s_.mode != MicropolarMode::Bounded) return {};
    return {havePrevious_ ? 1.0 : 0.0, previousEnergy_, previousInjected_, previousDt_, debt_};
}

void Micropolar::restoreState(const std::vector<double>& state) {
    if (s_.mode != MicropolarMode::Bounded) return Effect::restoreState(state);
    if (state.size() != 5) throw std::invalid_argument("micropolar: unexpected saved state");
    havePrevious_ = state[0] != 0;
    previousEnergy_ = state[1];
    previousInjected_ = state[2];
    previousDt_ = state[3];
    debt_ = state[4];
}

}  // namespace swirl
