#pragma once

#include "app/scene/scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include <unistd.h>

namespace swirl::test {

inline std::string sourcePath(const std::string& relative) { return std::string(SWIRL_SOURCE_DIR) + "/" + relative; }

// A scratch path under the system's temporary directory, private to this test process: two suites run at
// once (two build trees, ctest -j) never share one.
inline std::filesystem::path scratchPath(const std::string& name) {
    return std::filesystem::temp_directory_path() / ("swirl_" + std::to_string(getpid()) + "_" + name);
}

// A fresh, empty directory at scratchPath(name) for one test. It is removed when the test ends, unless the test
// failed: then it is kept and its path printed, so that the run's files can be read.
class ScratchDir {
public:
    explicit ScratchDir(const std::string& name) : path_(scratchPath(name)) {
        std::filesystem::remove_all(path_);
        std::filesystem::create_directories(path_);
    }
    ~ScratchDir() {
        if (::testing::Test::HasFailure()) {
            std::cerr << "kept " << path_.string() << " for the failure above\n";
            return;
        }
        std::error_code ignored;
        std::filesystem::remove_all(path_, ignored);
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;

    const std::filesystem::path& path() const { return path_; }
    std::filesystem::path operator/(const std::string& child) const { return path_ / child; }

private:
    std::filesystem::path path_;
};

// The whole file's bytes ("" when it cannot be read).
inline std::string readFile(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Builds a scene from an in-memory JSON document (validated like a file).
inline BuiltScene buildFromJson(const Json& scene) { return buildScene(resolveScene(scene, "<test>"), "<test>"); }

// Builds a shipped scene with overrides.
inline BuiltScene buildShipped(const std::string& relative, const std::vector<std::string>& overrides = {}) {
    const std::string path = sourcePath(relative);
    return buildScene(loadScene(path, overrides), path);
}

}  // namespace swirl::test
