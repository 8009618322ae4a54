// libFuzzer target for the scene front end (clang -fsanitize=fuzzer,address,undefined): every input must
// be built or rejected with a SceneError. Run it with scripts/fuzz.sh; inputs that crash it are copied to
// tests/fuzz/regressions/ and replayed by the default test suite.
#include "scene_input.h"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    // Named as if it sat next to the shipped scenes, so that their relative mesh paths resolve.
    static const std::string file = std::string(SWIRL_SOURCE_DIR) + "/assets/scenes/fuzz.json";
    swirl::fuzz::runSceneInput(std::string(reinterpret_cast<const char*>(data), size), file);
    return 0;
}
