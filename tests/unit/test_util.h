#pragma once

#include "app/scene/scene.h"

#include <string>

namespace swirl::test {

inline std::string sourcePath(const std::string& relative) { return std::string(SWIRL_SOURCE_DIR) + "/" + relative; }

// Builds a scene from an in-memory JSON document (validated like a file).
inline BuiltScene buildFromJson(const Json& scene) { return buildScene(resolveScene(scene, "<test>"), "<test>"); }

// Builds a shipped scene with overrides.
inline BuiltScene buildShipped(const std::string& relative, const std::vector<std::string>& overrides = {}) {
    const std::string path = sourcePath(relative);
    return buildScene(loadScene(path, overrides), path);
}

}  // namespace swirl::test
