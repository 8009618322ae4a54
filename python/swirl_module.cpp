// `import swirl`: scenes loaded as `swirl run` loads them, stepped from Python (docs/python.md). Errors are
// Python exceptions whose message is what the CLI prints after "error: ".
#include "python/bindings.h"
#include "python/session.h"

#include "app/run/checkpoint.h"
#include "coupling/mesh.h"

#include <pybind11/stl.h>

#include <tbb/global_control.h>

#include <memory>

namespace swirl::py {

namespace {

namespace pyb = pybind11;
using namespace pybind11::literals;

// The thread limit of swirl.set_threads, for the process (TBB's limit holds while this object lives).
std::unique_ptr<tbb::global_control> g_threadLimit;

void setThreads(int threads) {
    g_threadLimit.reset();
    if (threads > 0)
        g_threadLimit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                              std::size_t(threads));
}

int threads() { return int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)); }

std::unique_ptr<Session> load(const std::string& path, const std::vector<std::string>& overrides) {
    pyb::gil_scoped_release unlocked;  // building samples bodies and runs the first neighbor search
    return Session::fromFile(path, overrides);
}

std::unique_ptr<Session> fromDict(const pyb::object& scene, const std::vector<std::string>& overrides,
                                  const std::string& name) {
    Json raw = fromPython(scene);
    pyb::gil_scoped_release unlocked;
    return Session::fromJson(std::move(raw), overrides, name);
}

pyb::object resolve(const pyb::object& scene, const std::vector<std::string>& overrides) {
    if (pyb::isinstance<pyb::str>(scene)) return toPython(loadScene(scene.cast<std::string>(), overrides));
    Json raw = fromPython(scene);
    if (!raw.is_object()) throw SceneError("<dict>: (top level): expected an object");
    for (const auto& o : overrides) applyOverride(raw, o, "<dict>");
    return toPython(resolveScene(raw, "<dict>"));
}

std::unique_ptr<Session> resume(const std::string& checkpoint, const pyb::object& scene) {
    std::string path;
    std::unique_ptr<Json> json;
    if (pyb::isinstance<pyb::str>(scene))
        path = scene.cast<std::string>();
    else if (!scene.is_none())
        json = std::make_unique<Json>(fromPython(scene));
    pyb::gil_scoped_release unlocked;
    return Session::resume(checkpoint, path, json.get());
}

void bindScene(pyb::module_& m) {
    // A namespace of constructors: what a scene becomes is a Simulation.
    struct Scene {};
    pyb::class_<Scene>(m, "Scene", "Loads scenes into a swirl.Simulation (docs/python.md).")
        .def_static("load", &load, "path"_a, "overrides"_a = std::vector<std::string>{},
                    "A scene file with overrides \"path=value\" (as `swirl run --set`), built and ready to step.")
        .def_static("from_dict", &fromDict, "scene"_a, "overrides"_a = std::vector<std::string>{},
                    "name"_a = "<dict>",
                    "A scene given as a dict (the JSON of a scene file); `name` stands for the file in messages.")
        .def_static("resolve", &resolve, "scene"_a, "overrides"_a = std::vector<std::string>{},
                    "The validated scene (a path or a dict) with every default filled in, as `swirl check` reads it.")
        .def_static("resume", &resume, "checkpoint"_a, "scene"_a = pyb::none(),
                    "Continues a checkpoint (a file, or a run directory's newest) as `swirl resume` does; `scene` "
                    "(a path or a dict) replaces the scene file the checkpoint recorded.");
}

void bindErrors(pyb::module_& m) {
    // Subclasses of ValueError for bad input, RuntimeError for a run that went wrong; what() is the CLI's text.
    pyb::register_exception<SceneError>(m, "SceneError", PyExc_ValueError);
    pyb::register_exception<CheckpointError>(m, "CheckpointError", PyExc_ValueError);
    pyb::register_exception<MeshError>(m, "MeshError", PyExc_ValueError);
    pyb::register_exception<RunError>(m, "RunError", PyExc_RuntimeError);
}

}  // namespace

}  // namespace swirl::py

PYBIND11_MODULE(swirl, m) {
    namespace pyb = pybind11;
    using namespace pybind11::literals;
    m.doc() = "swirl: SPH fluid and rigid-body co-simulation, driven from Python (docs/python.md)";
    m.attr("__version__") = swirl::swirlVersion();
    swirl::py::bindErrors(m);
    swirl::py::bindScene(m);
    swirl::py::bindSimulation(m);
    m.def("set_threads", &swirl::py::setThreads, "threads"_a,
          "Limits the solver's threads for this process (0: all cores, the default). Bit-identical results need "
          "the same count, as with `swirl run --threads`.");
    m.def("threads", &swirl::py::threads, "the solver's thread limit now");
}
