#include "app/scene/scene.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <set>
#include <sstream>

namespace swirl {

namespace {

// Json::parse with a check that no object names a key twice: nlohmann keeps the last silently, so
// `"gravity": {...}, "gravity": {...}` would drop the first without a word. `where` starts the message
// ("FILE" or "FILE: --set '...'"), `base` is the JSON path of the parsed text in the scene ("" for a file).
Json parseWithoutDuplicateKeys(const std::string& text, const std::string& where, const std::string& base) {
    struct Level {
        bool object;
        std::string path;            // of this object or array
        std::set<std::string> keys;  // object: the keys so far
        std::string key;             // object: the current key
        std::size_t elements = 0;    // array: the elements so far
    };
    std::vector<Level> levels;
    const auto join = [](const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; };
    // The path of the value that starts now (an array counts it as its next element).
    const auto childPath = [&]() -> std::string {
        if (levels.empty()) return base;
        Level& top = levels.back();
        if (top.object) return join(top.path, top.key);
        return top.path + "[" + std::to_string(top.elements++) + "]";
    };
    const Json::parser_callback_t check = [&](int, Json::parse_event_t event, Json& parsed) {
        switch (event) {
            case Json::parse_event_t::object_start: levels.push_back({true, childPath(), {}, {}}); break;
            case Json::parse_event_t::array_start: levels.push_back({false, childPath(), {}, {}}); break;
            case Json::parse_event_t::object_end:
            case Json::parse_event_t::array_end: levels.pop_back(); break;
            case Json::parse_event_t::key: {
                Level& top = levels.back();
                top.key = parsed.get<std::string>();
                if (!top.keys.insert(top.key).second)
                    throw SceneError(where + ": " + join(top.path, top.key) + ": duplicate key (" +
                                     (top.path.empty() ? "the top level" : top.path) +
                                     " names it twice; JSON would keep the last silently)");
                break;
            }
            case Json::parse_event_t::value:
                if (!levels.empty() && !levels.back().object) ++levels.back().elements;
                break;
        }
        return true;
    };
    return Json::parse(text, check);
}

}  // namespace

Json parseSceneText(const std::string& text, const std::string& file) {
    try {
        return parseWithoutDuplicateKeys(text, file, "");
    } catch (const Json::parse_error& e) {
        // nlohmann's message names the line and column ("... at line 3, column 5: ...").
        std::string what = e.what();
        const auto pos = what.find("parse error");
        throw SceneError(file + ": malformed JSON: " + (pos == std::string::npos ? what : what.substr(pos)));
    } catch (const Json::out_of_range& e) {
        // A number beyond the range of a double ("1e999"): found by the scene fuzzer (tests/fuzz).
        std::string what = e.what();
        const auto pos = what.find("number overflow");
        throw SceneError(file + ": malformed JSON: " + (pos == std::string::npos ? what : what.substr(pos)) +
                         " (numbers must lie within ±1.8e308)");
    }
}

Json readSceneFile(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw SceneError(path + ": cannot open the scene file (does it exist, and is it readable?)");
    std::stringstream buffer;
    buffer << in.rdbuf();
    return parseSceneText(buffer.str(), path);
}

void applyOverride(Json& scene, const std::string& assignment, const std::string& file) {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0)
        throw SceneError(file + ": --set '" + assignment + "': expected path=value, e.g. simulation.end_time=2");
    const std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
    Json value;
    try {
        value = parseWithoutDuplicateKeys(text, file + ": --set '" + assignment + "'", path);
    } catch (const Json::parse_error&) {
        value = text;  // a bare word is a string: --set outputs.particles.format=ply
    } catch (const Json::out_of_range&) {
        throw SceneError(file + ": --set '" + assignment + "': the number is beyond the range of a double");
    }
    Json* node = &scene;
    std::size_t i = 0;
    while (i < path.size()) {
        if (path[i] == '.') {
            ++i;
            continue;
        }
        if (path[i] == '[') {
            const auto close = path.find(']', i);
            if (close == std::string::npos)
                throw SceneError(file + ": --set '" + assignment + "': missing ']' in the path");
            const std::string idx = path.substr(i + 1, close - i - 1);
            if (idx.empty() || !std::all_of(idx.begin(), idx.end(), [](unsigned char c) { return std::isdigit(c); }))
                throw SceneError(file + ": --set '" + assignment + "': array index '" + idx + "' is not a number");
            const std::size_t k = std::stoul(idx);
            if (!node->is_array() || k >= node->size())
                throw SceneError(file + ": --set '" + assignment + "': " + path.substr(0, i) + " has no element " + idx);
            node = &(*node)[k];
            i = close + 1;
            continue;
        }
        std::size_t end = path.find_first_of(".[", i);
        if (end == std::string::npos) end = path.size();
        const std::string key = path.substr(i, end - i);
        if (node->is_null()) *node = Json::object();
        if (!node->is_object())
            throw SceneError(file + ": --set '" + assignment + "': " + path.substr(0, i) + " is not an object");
        node = &(*node)[key];
        i = end;
    }
    *node = value;
}

Json loadScene(const std::string& path, const std::vector<std::string>& overrides) {
    Json raw = readSceneFile(path);
    if (!raw.is_object()) throw SceneError(path + ": (top level): expected an object");
    for (auto& o : overrides) applyOverride(raw, o, path);
    return resolveScene(raw, path);
}

}  // namespace swirl
