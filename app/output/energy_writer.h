// Energy per frame, energy.csv (outputs.energy): the fluid's kinetic, potential and micropolar rotational
// energy, its enstrophy, the work moving bodies did on it, and what the bounded micropolar transfer did;
// optionally the same kinetic energy and mean |∇×v| over a box region (how far turbulence travels).
// Rewritten whole and atomically each frame, so it is complete after any crash; a resumed run reads it back
// and drops the rows past the checkpoint's frame.
//
// Columns (J are J/m in 2D):
//   frame, time_s, kinetic_J = Σ ½ m |v|², potential_J = −Σ m g·x, rotational_J = Σ ½ m Θ |ω|²,
//   total_J (their sum), enstrophy_kg_per_s2 = Σ m |∇×v|² (difference curl over fluid neighbors),
//   body_work_J (∫ work of moving bodies on the fluid since t = 0), transfer_scale (the bounded micropolar
//   s of the last step; 1 in paper mode or without micropolar), transfer_injected_J (Σ over the run of what
//   the transfer added), region_kinetic_J, region_mean_curl_per_s (0 without a region), outside_particles and
//   outside_kinetic_J (fluid that has left simulation.domain, e.g. spray over an open basin's walls, falling
//   freely; included in kinetic_J), external_work_J (∫ since t = 0 of a lid's work through ν Δv and XSPH, the
//   micropolar torque τ's, and the energy emitters brought in less what sinks took out), viscous_dissipation_J
//   (∫ of what ν Δv and ζ Δω took out, Simulation::physicalPower), numerical_dissipation_J = E(first row) −
//   total_J + body_work_J + external_work_J − viscous_dissipation_J + transfer_injected_J: what the numerics
//   (pressure solves, XSPH, ω smoothing, time integration) took, the sum the bounded transfer's budget draws on
//   (transfer_injected_J ≤ β times it, to one step).
#pragma once

#include "app/scene/scene.h"
#include "fluid/simulation.h"

#include <optional>
#include <string>

namespace swirl {

class EnergyWriter {
public:
    EnergyWriter(std::string outDir, const EnergyOutputSettings& s, Simulation& sim);
    // Called after every step: accumulates the bodies' work and the transfer's injection.
    void afterStep(const Simulation& sim);
    // Appends frame `frame`'s row and rewrites energy.csv. Collective when the fluid is distributed: every process
    // calls it, and only the one with `write` (rank 0) writes.
    void writeFrame(Simulation& sim, int frame, bool write = true);
    // A resumed run: the rows of frames ≤ `frames` from an existing energy.csv, and the sums of the last one.
    void resume(int frames);

private:
    std::string dir_;
    EnergyOutputSettings s_;
    const class Micropolar* micropolar_ = nullptr;
    double bodyWork_ = 0, injected_ = 0, externalWork_ = 0, viscousDissipation_ = 0;  // J since t = 0
    std::optional<double> initialEnergy_;  // total_J of the first row
    std::string csv_;
};

}  // namespace swirl
