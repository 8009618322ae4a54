// One fuzz input through the scene front end: JSON parse, schema resolution, scene building. Shared by
// the libFuzzer target (scene_fuzz.cpp, clang) and the regression test that replays the inputs it found
// (tests/unit/fuzz_regression_test.cpp, default suite).
#pragma once

#include "app/scene/scene.h"

#include <cmath>
#include <string>

namespace swirl::fuzz {

enum class SceneInputResult { Built, Rejected, TooLarge };

// Largest |coordinate| / r over the numbers that place or size geometry: a cheap bound on the particles a
// scene would create, so that a fuzzed "particle_radius": 1e-9 is not an out-of-memory report.
inline double geometryExtentInRadii(const Json& j, double r) {
    double m = 0;
    if (j.is_number()) return std::abs(j.get<double>()) / r;
    if (j.is_array() || j.is_object())
        for (const auto& v : j) m = std::max(m, geometryExtentInRadii(v, r));
    return m;
}

// Any input must end in one of three ways: built, rejected with a SceneError (what a user would see), or
// skipped as too large to build in a fuzzing loop. Anything else (another exception type, a crash, a
// sanitizer report) is a bug; the caller lets it escape.
// `capSize` false builds whatever resolves (the regression test replays small, known files).
inline SceneInputResult runSceneInput(const std::string& text, const std::string& file = "fuzz.json",
                                      bool capSize = true) {
    Json resolved;
    try {
        resolved = resolveScene(parseSceneText(text, file), file);
    } catch (const SceneError&) {
        return SceneInputResult::Rejected;
    }
    const double r = resolved["simulation"]["particle_radius"].get<double>();
    const int dim = resolved["simulation"]["dimension"].get<int>();
    double extent = 0;
    for (const char* key : {"fluid", "boundaries", "rigid_bodies", "effects"})
        if (resolved.contains(key)) extent = std::max(extent, geometryExtentInRadii(resolved[key], r));
    if (resolved["simulation"].contains("domain"))
        extent = std::max(extent, geometryExtentInRadii(resolved["simulation"]["domain"], r));
    if (capSize && extent > (dim == 3 ? 60.0 : 400.0)) return SceneInputResult::TooLarge;
    try {
        BuiltScene scene = buildScene(resolved, file);
        (void)scene;
    } catch (const SceneError&) {
        return SceneInputResult::Rejected;
    }
    return SceneInputResult::Built;
}

}  // namespace swirl::fuzz
