// FNV-1a 64-bit over bytes: the integrity check of checkpoints and the bit-identity check of particle states
// (determinism tests, benchmark A/B runs). Not a cryptographic hash; fast, and any changed bit changes it.
#pragma once

#include "fluid/simulation.h"

#include <cstddef>
#include <cstdint>

namespace swirl {

constexpr std::uint64_t kFnv1aOffsetBasis = 1469598103934665603ULL;
constexpr std::uint64_t kFnv1aPrime = 1099511628211ULL;

// Continues the hash `h` over n bytes (pass the previous result to hash several buffers as one).
inline std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = kFnv1aOffsetBasis) {
    const unsigned char* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * kFnv1aPrime;
    return h;
}

// The fluid's positions then velocities, byte for byte: equal checksums mean bit-identical states.
inline std::uint64_t stateChecksum(const Simulation& sim) {
    const std::size_t bytes = sim.fluid().size() * sizeof(Vec3);
    const std::uint64_t h = fnv1a(sim.fluid().get<Vec3>("x").data(), bytes);
    return fnv1a(sim.fluid().get<Vec3>("v").data(), bytes, h);
}

}  // namespace swirl
