// swirl.Simulation. The particle fields are numpy arrays over the particle store's own memory: no copy, and
// writing through them changes the simulation. They stay valid only until the next step (see fieldView).
#include "python/bindings.h"
#include "python/session.h"

#include "coupling/rigid_coupling.h"
#include "fluid/checksum.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <limits>

namespace swirl::py {

namespace pyb = pybind11;
using namespace pybind11::literals;

static_assert(sizeof(Vec3) == 3 * sizeof(Real), "a Vec3 field must be an n x 3 array without padding");

pyb::object toPython(const Json& j) { return pyb::module_::import("json").attr("loads")(j.dump()); }

Json fromPython(const pyb::handle& obj) {
    const std::string text = pyb::str(pyb::module_::import("json").attr("dumps")(obj, "allow_nan"_a = false));
    return Json::parse(text);
}

namespace {

// A view of fluid field `name` (Real: shape (n,), Vec3: (n, 3)) that keeps `owner` (the Python Simulation)
// alive. Why only until the next step: every sort_every steps the store re-orders all fields in place (row i
// is then another particle), and emitters and sinks resize them (the memory may move). Read it again after
// stepping.
pyb::array storeView(pyb::object owner, ParticleStore& store, const std::string& name) {
    FieldBase* base = store.find(name);
    if (!base || !base->persistent())
        throw pyb::key_error("no particle field '" + name + "' (Simulation.field_names lists the fluid's)");
    const auto n = pyb::ssize_t(store.size());
    Real* data = static_cast<Real*>(base->rawData());
    if (base->type() == typeid(Vec3))
        return pyb::array_t<Real>({n, pyb::ssize_t(3)}, {pyb::ssize_t(sizeof(Vec3)), pyb::ssize_t(sizeof(Real))}, data,
                                  owner);
    if (base->type() == typeid(Real)) return pyb::array_t<Real>({n}, {pyb::ssize_t(sizeof(Real))}, data, owner);
    throw pyb::type_error("fluid field '" + name + "' is neither a scalar nor a 3-vector per particle");
}

pyb::array fieldView(pyb::object owner, Session& s, const std::string& name) {
    return storeView(owner, s.sim().fluid(), name);
}

std::vector<std::string> persistentFieldNames(const Session& s) {
    std::vector<std::string> names;
    for (const auto& n : s.sim().fluid().fieldNames())
        if (s.sim().fluid().find(n)->persistent()) names.push_back(n);
    return names;
}

// Pressure p = κ ρ² / ρ0 (Pa), as the PLY frames write it (app/output/ply_writer.cpp): the solver keeps κ, not
// p, so this is a new array.
pyb::array_t<double> pressure(Session& s) {
    const auto& rho = s.sim().fluid().get<Real>("density").values();
    const auto& kappa = s.sim().fluid().get<Real>("dfsph.kappa").values();
    const double rho0 = s.sim().restDensity();
    pyb::array_t<double> p(pyb::ssize_t(rho.size()));
    auto out = p.mutable_unchecked<1>();
    for (std::size_t i = 0; i < rho.size(); ++i) out(pyb::ssize_t(i)) = double(kappa[i]) * rho[i] * rho[i] / rho0;
    return p;
}

pyb::tuple vec(const Vec3d& v) { return pyb::make_tuple(v.x(), v.y(), v.z()); }

pyb::dict bodyDict(const BodyState& b) {
    pyb::dict d;
    d["name"] = b.name;
    d["motion"] = bodyMotionName(b.motion);
    d["mass"] = b.mass;      // kg (per metre of depth in 2D)
    d["volume"] = b.volume;  // m³ (m² in 2D)
    d["position"] = vec(b.centreOfMass);  // m
    d["origin"] = vec(b.origin);          // the shape's local origin, m
    d["orientation"] = pyb::make_tuple(b.orientation.w(), b.orientation.x(), b.orientation.y(), b.orientation.z());
    d["velocity"] = vec(b.linearVelocity);          // m/s
    d["angular_velocity"] = vec(b.angularVelocity);  // rad/s
    d["fluid_force"] = vec(b.fluidForce);            // N, over the last step
    d["fluid_torque"] = vec(b.fluidTorque);          // N m about the centre of mass
    d["mean_fluid_force"] = vec(b.meanFluidForce);
    d["mean_fluid_torque"] = vec(b.meanFluidTorque);
    d["motor_torque"] = b.motorTorque;  // N m (motor bodies)
    d["boundary_particles"] = b.boundaryParticles;
    return d;
}

pyb::list bodies(const Session& s) {
    pyb::list out;
    if (s.scene().rigid)
        for (const BodyState& b : s.scene().rigid->states()) out.append(bodyDict(b));
    return out;
}

pyb::dict body(const Session& s, const std::string& name) {
    if (s.scene().rigid)
        for (const BodyState& b : s.scene().rigid->states())
            if (b.name == name) return bodyDict(b);
    throw pyb::key_error("no rigid body named '" + name + "'");
}

pyb::dict lastStep(const Session& s) {
    const StepReport& r = s.sim().lastStep();
    return pyb::dict("dt"_a = r.dt, "pressure_iterations"_a = r.pressureIterations,
                     "divergence_iterations"_a = r.divergenceIterations,
                     "density_error_percent"_a = r.densityErrorPercent,
                     "divergence_error_percent"_a = r.divergenceErrorPercent, "max_speed"_a = r.maxSpeed);
}

pyb::dict diagnostics(Session& s) {
    const Diagnostics d = s.sim().diagnostics();
    return pyb::dict("kinetic_energy"_a = d.kineticEnergy, "potential_energy"_a = d.potentialEnergy,
                     "linear_momentum"_a = vec(d.linearMomentum), "max_speed"_a = d.maxSpeed,
                     "non_finite"_a = d.nonFinite, "outside_domain"_a = d.outsideDomain,
                     "max_density_error_percent"_a = d.maxDensityErrorPercent);
}

void bindClock(pyb::class_<Session>& c) {
    c.def_property_readonly("time", [](const Session& s) { return s.sim().time(); }, "simulated time, s")
        .def_property_readonly("dt", [](const Session& s) { return s.sim().dt(); }, "Δt of the last step, s")
        .def_property_readonly("steps", [](const Session& s) { return s.sim().stepCount(); })
        .def_property_readonly("frame", &Session::frameNumber, "the frame `swirl run` would write now (1 at t = 0)")
        .def_property_readonly("fps", [](const Session& s) { return s.scene().fps; }, "frames per second, 1/s")
        .def_property_readonly("end_time", [](const Session& s) { return s.scene().endTime; }, "the scene's, s")
        .def_property_readonly("name", [](const Session& s) { return s.scene().name; })
        .def_property_readonly("dimension", [](const Session& s) { return s.sim().dimension(); })
        .def_property_readonly("particle_radius", [](const Session& s) { return s.sim().settings().particleRadius; }, "m")
        .def_property_readonly("support_radius", [](const Session& s) { return s.sim().settings().supportRadius(); },
                               "kernel support h = 4r, m")
        .def_property_readonly("particle_mass", [](const Session& s) { return double(s.sim().particleMass()); }, "kg")
        .def_property_readonly("rest_density", [](const Session& s) { return double(s.sim().restDensity()); }, "kg/m³")
        .def_property_readonly("fluid_count", [](const Session& s) { return s.sim().fluid().size(); })
        .def("__len__", [](const Session& s) { return s.sim().fluid().size(); })
        .def_property_readonly("scene", [](const Session& s) { return toPython(s.resolved()); },
                               "the resolved scene (every default filled in) as a dict")
        .def_property_readonly("last_step", &lastStep)
        .def("diagnostics", &diagnostics);
}

void bindStepping(pyb::class_<Session>& c) {
    c.def("step", [](Session& s, double until) {
             pyb::gil_scoped_release unlocked;
             return s.step(until);
         },
         "until"_a = std::numeric_limits<double>::infinity(),
         "One step, never past `until` (s) nor the next frame time k/fps (as `swirl run` steps). Returns Δt, s. "
         "Particle views taken before it are stale.")
        .def("run_to", [](Session& s, double t) {
             pyb::gil_scoped_release unlocked;
             return s.runTo(t);
         },
         "t"_a, "Steps to time t (s) landing on the frame times, as `swirl run --end-time t`; returns the steps taken.")
        .def("checksum", [](const Session& s) { return stateChecksum(s.sim()); },
             "FNV-1a 64 of the fluid's x then v bytes (fluid/checksum.h): equal means bit-identical states");
}

void bindFields(pyb::class_<Session>& c) {
    struct Named {
        const char* name;
        const char* doc;
    };
    for (const Named f : {Named{"x", "positions, m: an (n, 3) view of the store (no copy; stale after the next step)"},
                          Named{"v", "velocities, m/s: an (n, 3) view of the store (stale after the next step)"},
                          Named{"density", "densities, kg/m³: an (n,) view of the store (stale after the next step)"}}) {
        const std::string name = f.name;
        c.def_property_readonly(f.name, [name](pyb::object self) { return fieldView(self, self.cast<Session&>(), name); },
                                f.doc);
    }
    c.def_property_readonly("kappa", [](pyb::object self) { return fieldView(self, self.cast<Session&>(), "dfsph.kappa"); },
                            "DFSPH's stiffness κ, m²/s² (p = κ ρ² / ρ0)");
    c.def_property_readonly("omega", [](pyb::object self) {
        Session& s = self.cast<Session&>();
        if (!s.sim().fluid().has("micropolar.omega"))
            throw pyb::attribute_error("the scene names no micropolar effect (effects.micropolar): there is no omega");
        return fieldView(self, s, "micropolar.omega");
    }, "micropolar angular velocity ω, rad/s (only with effects.micropolar)");
    c.def("field", [](pyb::object self, const std::string& name) { return fieldView(self, self.cast<Session&>(), name); },
          "name"_a, "any fluid field by its store name (field_names), as a view");
    c.def_property_readonly("field_names", &persistentFieldNames);
    c.def_property_readonly("boundary_x", [](pyb::object self) {
        pyb::array view = storeView(self, self.cast<Session&>().sim().boundary(), "x");
        // Read-only: the samples' volumes ψ were computed for these positions, and moving walls is the scene's.
        view.attr("setflags")("write"_a = false);
        return view;
    }, "boundary sample positions (walls, then moving bodies' samples), m: a read-only (m, 3) view");
    c.def("pressure", &pressure, "p = κ ρ² / ρ0, Pa: a new array (the store keeps κ)");
}

pyb::dict probeSamples(const Session& s) {
    pyb::dict pressure, gauges, forces, out;
    if (const ProbeWriter* p = s.probes()) {
        const ProbeSettings& ps = p->settings();
        for (std::size_t k = 0; k < ps.pressure.size(); ++k) pressure[pyb::str(ps.pressure[k].name)] = p->lastPressures()[k];
        for (std::size_t k = 0; k < ps.gauges.size(); ++k) gauges[pyb::str(ps.gauges[k].name)] = p->lastGaugeHeights()[k];
        for (std::size_t k = 0; k < ps.forces.size(); ++k) {
            const RegionLoad& l = p->lastLoad(k);
            pyb::dict f;
            f["force"] = pyb::make_tuple(l.force.x(), l.force.y(), l.force.z());
            f["moment"] = pyb::make_tuple(l.moment.x(), l.moment.y(), l.moment.z());
            forces[pyb::str(ps.forces[k].name)] = f;
        }
    }
    out["pressure"] = pressure;
    out["gauges"] = gauges;
    out["forces"] = forces;
    return out;
}

void bindOutputs(pyb::class_<Session>& c) {
    c.def_property_readonly("bodies", &bodies, "the rigid bodies' states after the last step, one dict each")
        .def("body", &body, "name"_a)
        .def("write_frame", &Session::writeFrame, "directory"_a, "frame"_a = 0,
             "particles.NNNN.ply as `swirl run` writes it (frame 0: the number of the current time); returns the path")
        .def("write_checkpoint", &Session::writeCheckpoint, "directory"_a, "end_time"_a = -1.0,
             "directory/checkpoint.<step>.swck, which `swirl resume` and Scene.resume continue; returns the path")
        .def("probes", &probeSamples,
             "the latest sample of each of the scene's outputs.probes, taken at its own rate as `swirl run` takes it: "
             "{'pressure': {name: Pa}, 'gauges': {name: m}, 'forces': {name: {'force': (x, y, z), 'moment': (x, y, z)}}} "
             "(N and N m; per metre in 2D); empty dicts without probes")
        .def("write_probes", &Session::writeProbes, "directory"_a, "plot"_a = true,
             "probes_pressure.csv, probes_gauges.csv, probes_forces.csv of every sample so far (and with plot, "
             "probes.gp and the PNGs when gnuplot is installed) into directory, as `swirl run` writes them");
}

}  // namespace

void bindSimulation(pyb::module_& m) {
    pyb::class_<Session> c(m, "Simulation",
                           "A scene being run (made by Scene.load, Scene.from_dict or Scene.resume).");
    bindClock(c);
    bindStepping(c);
    bindFields(c);
    bindOutputs(c);
}

}  // namespace swirl::py
