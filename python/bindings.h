// The pieces of the `swirl` Python module (swirl_module.cpp defines the module and calls them).
#pragma once

#include "app/scene/scene_schema.h"

#include <pybind11/pybind11.h>

namespace swirl::py {

// swirl.Simulation: stepping, particle fields as numpy views, bodies, frames and checkpoints.
void bindSimulation(pybind11::module_& m);

// A JSON document as Python objects (dicts, lists, floats, ...) and back, through Python's json module: what a
// scene dict may hold is what json.dumps accepts.
pybind11::object toPython(const Json& j);
Json fromPython(const pybind11::handle& obj);

}  // namespace swirl::py
