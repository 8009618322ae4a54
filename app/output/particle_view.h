// The particles an exporter reads (app/render: VDB files, previews), as plain arrays: a live simulation's fields
// or particles gathered from several MPI ranks. Free of OpenVDB, so the run loop can hand them to the render
// plugin (app/output/frame_outputs.h).
#pragma once

#include "fluid/simulation.h"

#include <cstddef>

namespace swirl {

// The particles an export reads: views into the simulation's fields (or a test's arrays).
struct ParticleView {
    std::size_t size = 0;
    const Vec3* position = nullptr;  // m
    const Vec3* velocity = nullptr;  // m/s
    const Vec3* omega = nullptr;     // 1/s, micropolar angular velocity; null when micropolar is off
    const Real* density = nullptr;   // kg/m³
    double radius = 0;               // particle radius r, m
    double mass = 0;                 // kg per particle (ρ0 (2r)^d)
    double restDensity = 1000;       // ρ0, kg/m³
};
ParticleView viewOf(const Simulation& sim);

}  // namespace swirl
