// The scene parameter registry: every key a scene may contain, with its type, default, unit, valid range
// and a one-line description. It drives validation (`swirl run`, `swirl check`), default filling, and
// the listing of `swirl params`. Paths use dots for objects and [] for array elements, e.g.
// "fluid.blocks[].min".
#pragma once

#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace swirl {

using Json = nlohmann::ordered_json;

enum class ParamType { Number, Integer, Boolean, String, Vector, Object, OptionalObject, ObjectArray };

struct ParamSpec {
    std::string path;
    ParamType type;
    Json defaultValue;  // null for a required leaf
    std::string unit;
    double min = -1e300;
    double max = 1e300;
    bool minExclusive = false;
    std::vector<std::string> choices;  // String: allowed values
    std::string description;
};

const std::vector<ParamSpec>& sceneParameters();

// A scene error names the file, the JSON path and what was expected.
class SceneError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Validates `scene` against the registry and returns it with every default filled in. Unknown keys,
// wrong types, out-of-range values and missing required keys throw SceneError("FILE: PATH: ...").
Json resolveScene(const Json& scene, const std::string& file);

// The registry as a table, one row per parameter: Markdown (`swirl params --markdown`, the table in
// docs/scene_format.md) or aligned plain text.
std::string formatParameters(bool markdown);

// "number in (0, 10] m"-style text for a spec (used in messages and `swirl params`).
std::string describeExpected(const ParamSpec& spec);

}  // namespace swirl
