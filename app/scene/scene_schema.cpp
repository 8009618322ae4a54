#include "app/scene/scene_schema.h"

#include <cstdio>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace swirl {

namespace {

using T = ParamType;
constexpr double inf = 1e300;

ParamSpec leaf(std::string path, T type, Json def, std::string unit, double lo, double hi, std::string desc,
               bool loExclusive = false) {
    ParamSpec s;
    s.path = std::move(path);
    s.type = type;
    s.defaultValue = std::move(def);
    s.unit = std::move(unit);
    s.min = lo;
    s.max = hi;
    s.minExclusive = loExclusive;
    s.description = std::move(desc);
    return s;
}
ParamSpec object(std::string path, T type, std::string desc) {
    return leaf(std::move(path), type, Json(), "", -inf, inf, std::move(desc));
}
ParamSpec choice(std::string path, std::string def, std::vector<std::string> choices, std::string desc) {
    ParamSpec s = leaf(std::move(path), T::String, def, "", -inf, inf, std::move(desc));
    s.choices = std::move(choices);
    return s;
}
ParamSpec vec(std::string path, Json def, std::string unit, std::string desc) {
    return leaf(std::move(path), T::Vector, std::move(def), std::move(unit), -inf, inf, std::move(desc));
}

std::vector<ParamSpec> buildRegistry() {
    std::vector<ParamSpec> p;
    p.push_back(leaf("name", T::String, "scene", "", -inf, inf, "scene name, written into output metadata"));
    p.push_back(leaf("description", T::String, "", "", -inf, inf, "free text for people reading the scene"));

    p.push_back(object("simulation", T::Object, "resolution, time stepping and pressure solver"));
    p.push_back(leaf("simulation.dimension", T::Integer, 3, "", 2, 3, "2 (unit depth, 2D kernel) or 3"));
    p.push_back(leaf("simulation.particle_radius", T::Number, 0.025, "m", 0, 10,
                     "fluid particle radius r; lattice spacing 2r, kernel support 4r", true));
    p.push_back(leaf("simulation.end_time", T::Number, 5.0, "s", 0, 1e6, "simulated time at which the run stops"));
    p.push_back(leaf("simulation.fps", T::Number, 30.0, "1/s", 0, 1e4, "output frames per simulated second", true));
    p.push_back(leaf("simulation.sort_every", T::Integer, 32, "steps", 0, 1e6,
                     "steps between Morton re-sorts of the particles for cache locality (0: never)"));
    p.push_back(leaf("simulation.rigid_substeps", T::Integer, 1, "", 1, 1000, "Bullet steps per fluid step"));
    p.push_back(leaf("simulation.rigid_contact_gap", T::Number, 1.0, "particle diameters", 0, 10,
                     "gap left between two surfaces (body–wall, body–body) when Bullet's contact takes over: a film "
                     "thinner than one particle cannot be resolved, and driving a body into it blows the film out"));
    p.push_back(object("simulation.time_step", T::Object, "adaptive time step from the CFL condition"));
    p.push_back(leaf("simulation.time_step.cfl", T::Number, 1.0, "", 0, 2,
                     "CFL factor λ: Δt = λ · 0.4 · 2r / max|v|", true));
    p.push_back(leaf("simulation.time_step.min", T::Number, 1e-5, "s", 0, 1, "smallest allowed time step", true));
    p.push_back(leaf("simulation.time_step.max", T::Number, 5e-3, "s", 0, 1, "largest allowed time step", true));
    p.push_back(leaf("simulation.time_step.viscous", T::Number, 0.25, "", 0, 0.38,
                     "C_ν: with viscosity (or micropolar ν, ζ) Δt ≤ C_ν (2r)²/ν; the explicit SPH Laplacian is unstable above 0.38 in 2D, 0.34 in 3D", true));
    p.push_back(object("simulation.pressure", T::Object, "DFSPH pressure solver (Bender & Koschier 2017)"));
    p.push_back(choice("simulation.pressure.iteration", "cg", {"cg", "bounded_cg", "jacobi"},
                       "how each DFSPH solve iterates: preconditioned conjugate gradients (fast in deep columns; its pressure may go negative, which clumps spray into pairs), bounded_cg (conjugate gradients inside an active-set loop that keeps the pressure ≥ 0: no tension, 1.07× CG's time on the 118k bench), or the paper's Jacobi (pressure ≥ 0, slow in deep columns)"));
    p.push_back(leaf("simulation.pressure.max_density_error_percent", T::Number, 0.01, "%", 0, 100,
                     "tolerance of the constant-density solve: mean (ρ − ρ0)/ρ0", true));
    p.push_back(leaf("simulation.pressure.max_divergence_error_percent", T::Number, 0.1, "%", 0, 100,
                     "tolerance of the divergence solve: mean Δt (Dρ/Dt)/ρ0", true));
    p.push_back(leaf("simulation.pressure.min_iterations", T::Integer, 2, "", 0, 10000,
                     "fewest constant-density iterations per step"));
    p.push_back(leaf("simulation.pressure.max_iterations", T::Integer, 100, "", 1, 10000,
                     "most constant-density iterations per step (steps that hit it are counted)"));
    p.push_back(leaf("simulation.pressure.divergence_solver", T::Boolean, true, "", -inf, inf,
                     "enforce a divergence-free velocity field each step"));
    p.push_back(leaf("simulation.pressure.min_divergence_iterations", T::Integer, 1, "", 0, 10000,
                     "fewest divergence iterations per step (0 skips it when the warm start meets the tolerance: "
                     "faster, less energy-conserving)"));
    p.push_back(leaf("simulation.pressure.max_divergence_iterations", T::Integer, 100, "", 1, 10000,
                     "most divergence iterations per step"));
    p.push_back(leaf("simulation.pressure.cg_stop_on_compression", T::Boolean, false, "", -inf, inf,
                     "cg: stop when the mean compression is below tolerance, leaving expansion uncorrected "
                     "(~18 % fewer iterations, less energy-conserving)"));
    p.push_back(leaf("simulation.pressure.implicit_bodies", T::Boolean, true, "", -inf, inf,
                     "cg: dynamic rigid bodies respond to the pressure inside the solve (false: explicit coupling, "
                     "cheaper per iteration; bodies pressed on fluid films can be kicked away)"));
    p.push_back(leaf("simulation.pressure.correction_speed_share", T::Number, 0.33, "", 0, 10,
                     "κ_c: the constant-density solve removes a compression the particles already have no faster than "
                     "moving them apart at κ_c × the scene's speed scale (free fall over the domain's height, or the "
                     "fastest inflow, lid or body): a particle squeezed under a landing body is pushed out over a few "
                     "steps instead of blown out in one. 0: no limit"));
    p.push_back(leaf("simulation.pressure.warm_start", T::Number, 0.5, "", 0, 1,
                     "cg, jacobi: share of last step's pressure the constant-density solve applies before iterating "
                     "(0 disables its warm start)"));
    p.push_back(leaf("simulation.pressure.divergence_warm_start", T::Number, 0.5, "", 0, 1,
                     "cg, jacobi: the same share for the divergence solve (0: from zero, ~5 % faster, less accurate "
                     "forces on bodies at rest)"));
    p.push_back(leaf("simulation.pressure.bounded_warm_start", T::Number, 0.7, "", 0, 1,
                     "bounded_cg: the same share for its density solve (its divergence solve starts from zero)"));
    p.push_back(object("simulation.domain", T::OptionalObject,
                       "region the fluid must stay in: leaving it stops the run (default: the boundaries and fluid blocks, plus 4r; "
                       "fluid leaving it is then an error only when every block starts in a closed tank)"));
    p.push_back(vec("simulation.domain.min", Json(), "m", "lower corner"));
    p.push_back(vec("simulation.domain.max", Json(), "m", "upper corner"));

    p.push_back(object("fluid", T::Object, "the fluid and where it starts"));
    p.push_back(leaf("fluid.density", T::Number, 1000.0, "kg/m³", 0, 1e5, "rest density ρ0", true));
    p.push_back(object("fluid.blocks", T::ObjectArray, "boxes filled with particles on a lattice of spacing 2r"));
    p.push_back(vec("fluid.blocks[].min", Json(), "m", "lower corner of the block"));
    p.push_back(vec("fluid.blocks[].max", Json(), "m", "upper corner of the block"));
    p.push_back(vec("fluid.blocks[].velocity", Json::array({0, 0, 0}), "m/s", "initial velocity"));

    p.push_back(object("boundaries", T::ObjectArray, "static walls, sampled into Akinci boundary particles"));
    p.push_back(choice("boundaries[].shape", "box", {"box"}, "boundary shape"));
    p.push_back(vec("boundaries[].min", Json(), "m", "lower corner of the box"));
    p.push_back(vec("boundaries[].max", Json(), "m", "upper corner of the box"));
    p.push_back(leaf("boundaries[].inside", T::Boolean, true, "", -inf, inf,
                     "true: a tank holding the fluid inside; false: a solid obstacle"));
    p.push_back(leaf("boundaries[].open_top", T::Boolean, false, "", -inf, inf, "tank without a lid (no wall at max y)"));
    p.push_back(vec("boundaries[].lid_velocity", Json::array({0, 0, 0}), "m/s",
                    "tangential velocity of the wall at max y (a sliding lid; the samples stay in place)"));

    p.push_back(object("rigid_bodies", T::ObjectArray,
                       "rigid bodies coupled two-way with the fluid through Bullet (none: no Bullet world is built)"));
    p.push_back(leaf("rigid_bodies[].name", T::String, Json(), "", -inf, inf, "name in bodies.csv and messages"));
    p.push_back(choice("rigid_bodies[].shape", "box", {"box", "sphere", "cylinder", "plane", "mesh"},
                       "primitive, or a mesh file (2D: box, sphere, plane); a plane is a sheet in local xz sized by size x, z"));
    p.push_back(vec("rigid_bodies[].size", Json::array({0.2, 0.2, 0.2}), "m", "box: edge lengths (2D: [w, h]; the depth is 1 m)"));
    p.push_back(leaf("rigid_bodies[].radius", T::Number, 0.1, "m", 0, 1e4, "sphere and cylinder radius", true));
    p.push_back(leaf("rigid_bodies[].height", T::Number, 0.2, "m", 0, 1e4, "cylinder height (along its local y)", true));
    p.push_back(leaf("rigid_bodies[].mesh", T::String, "", "", -inf, inf,
                     "mesh file (any format assimp reads), relative to the scene file"));
    p.push_back(leaf("rigid_bodies[].scale", T::Number, 1.0, "", 0, 1e6, "mesh units to metres", true));
    p.push_back(vec("rigid_bodies[].position", Json::array({0, 0, 0}), "m", "where the shape's local origin is placed"));
    p.push_back(leaf("rigid_bodies[].rotation", T::Vector, Json::array({0, 0, 0}), "deg", -inf, inf,
                     "Euler angles [x, y, z], applied x first (2D: [0, 0, z])"));
    p.push_back(choice("rigid_bodies[].type", "static", {"static", "dynamic", "kinematic", "motor"},
                       "static; dynamic (Bullet); kinematic (constant velocities); motor (hinge driven at rpm)"));
    p.push_back(leaf("rigid_bodies[].density", T::Number, 0.0, "kg/m³", 0, 1e6,
                     "body density (dynamic and motor bodies: give density or mass)"));
    p.push_back(leaf("rigid_bodies[].mass", T::Number, 0.0, "kg", 0, 1e9, "body mass (kg per metre of depth in 2D)"));
    p.push_back(leaf("rigid_bodies[].friction", T::Number, 0.5, "", 0, 10, "Coulomb friction in body contacts"));
    p.push_back(leaf("rigid_bodies[].restitution", T::Number, 0.0, "", 0, 1, "bounciness in body contacts"));
    p.push_back(vec("rigid_bodies[].velocity", Json::array({0, 0, 0}), "m/s", "initial (dynamic) or constant (kinematic) velocity"));
    p.push_back(leaf("rigid_bodies[].angular_velocity", T::Vector, Json::array({0, 0, 0}), "rad/s", -inf, inf,
                     "initial or constant angular velocity, world frame (2D: [0, 0, ω])"));
    p.push_back(object("rigid_bodies[].path", T::ObjectArray,
                       "kinematic: keyframes of the shape's origin, linearly interpolated, held after the last"));
    p.push_back(leaf("rigid_bodies[].path[].time", T::Number, Json(), "s", 0, 1e6, "keyframe time"));
    p.push_back(vec("rigid_bodies[].path[].position", Json(), "m", "where the shape's origin is at that time"));
    p.push_back(leaf("rigid_bodies[].surface_offset", T::Number, -1.0, "m", -1, 10,
                     "depth of the boundary samples below the surface (−1: the calibrated 1.2 r; 0 for sheets "
                     "thinner than 2.4 r)"));
    p.push_back(object("rigid_bodies[].motor", T::OptionalObject, "type motor: a hinge through the centre of mass"));
    p.push_back(vec("rigid_bodies[].motor.axis", Json::array({0, 1, 0}), "", "hinge axis, world frame"));
    p.push_back(leaf("rigid_bodies[].motor.rpm", T::Number, 150.0, "1/min", -1e5, 1e5,
                     "target angular speed about the axis (right-handed)"));
    p.push_back(leaf("rigid_bodies[].motor.max_torque", T::Number, 100.0, "N m", 0, 1e9,
                     "most torque the motor applies", true));

    p.push_back(object("effects", T::Object, "the physics the step runs; an effect not named costs nothing"));
    p.push_back(object("effects.gravity", T::OptionalObject, "uniform gravity"));
    p.push_back(vec("effects.gravity.g", Json::array({0, -9.81, 0}), "m/s²", "gravitational acceleration"));
    p.push_back(object("effects.xsph", T::OptionalObject, "XSPH velocity smoothing (paper Section 5)"));
    p.push_back(leaf("effects.xsph.epsilon", T::Number, 0.002, "", 0, 1, "smoothing coefficient ε (paper: 0.002)"));

    p.push_back(object("effects.viscosity", T::OptionalObject, "kinematic viscosity ν Δv (SPH Laplacian, paper Section 4)"));
    p.push_back(leaf("effects.viscosity.nu", T::Number, 1e-6, "m²/s", 0, 100, "kinematic viscosity ν (water: 1e-6)"));
    p.push_back(object("effects.micropolar", T::OptionalObject, "micropolar turbulence model (paper eqs. 6–9)"));
    p.push_back(leaf("effects.micropolar.transfer", T::Number, 0.1, "m²/s", -100, 100,
                     "transfer coefficient ν_t between v and ω (paper: 0.05–0.3); must be ≥ −ν"));
    p.push_back(leaf("effects.micropolar.inertia", T::Number, 2.0, "m²", 0, 1e6, "microinertia Θ (paper: 2)", true));
    p.push_back(leaf("effects.micropolar.omega_xsph", T::Number, 0.125, "", 0, 1,
                     "XSPH coefficient η for ω (paper: 0.125)"));
    p.push_back(leaf("effects.micropolar.viscosity", T::Number, 0.0, "m²/s", 0, 100,
                     "kinematic viscosity ν of eqs. (6)–(7): adds ν Δv and raises the transfer to ν + ν_t"));
    p.push_back(leaf("effects.micropolar.rotational_viscosity", T::Number, 0.0, "m²/s", 0, 100,
                     "rotational viscosity ζ (ζ Δω)"));
    p.push_back(vec("effects.micropolar.torque", Json::array({0, 0, 0}), "N m/m³", "external torque density τ (2D: [0, 0, τ])"));
    p.push_back(choice("effects.micropolar.mode", "bounded", {"bounded", "paper"},
                       "bounded: the transfer is scaled each step so that it adds at most the energy the last step's "
                       "numerical dissipation removed (never more energy than the scene put in); paper: eqs. (8)–(9) as "
                       "printed, which gain energy at ν_t ≥ 0.1 (docs/micropolar.md)"));
    p.push_back(leaf("effects.micropolar.restitution", T::Number, 0.5, "", 0, 1,
                     "bounded mode: share β of the last step's dissipation the transfer may give back; 1 keeps a closed "
                     "tank 4x livelier than CSPH but lets a driven scene (motor, inflow) accumulate its input, 0.5 "
                     "reaches a steady state (docs/micropolar.md)"));
    p.push_back(choice("effects.micropolar.curl", "symmetric", {"symmetric", "difference"},
                       "discrete ∇×ω of the linear transfer: symmetric (Price 2010, the paper's; conserves momentum) "
                       "or difference (the authors' library; zero for uniform ω at a free surface)"));
    p.push_back(leaf("effects.micropolar.walls_in_curl", T::Boolean, true, "", -inf, inf,
                     "whether wall and body samples (and no-slip ghosts) enter both curls; false: fluid neighbors "
                     "only, as the authors' library"));
    p.push_back(leaf("effects.micropolar.one_pass", T::Boolean, true, "", -inf, inf,
                     "the model's neighbour sums run in the DFSPH factors' pass, before the divergence solve (the "
                     "curl reads v before it: 0.8-3.4 % different on the bench); false: after the divergence solve, in a "
                     "pass of their own, ~3.5 ms (5 %) more per step on the 118k bench (docs/micropolar.md, section 6)"));
    p.push_back(leaf("effects.micropolar.body_spin", T::Boolean, false, "", -inf, inf,
                     "moving rigid bodies enter the ω smoothing with their angular velocity, solved implicitly with "
                     "the body, which receives the opposite torque; conserves fluid + body angular momentum, but at "
                     "Θ = 2 m² a 60 RPM paddle then needs ~150× the classical motor work (docs/micropolar.md, section 5)"));
    p.push_back(object("effects.vorticity_confinement", T::OptionalObject,
                       "vorticity confinement (Macklin & Müller 2013), the paper's VCSPH comparator"));
    p.push_back(leaf("effects.vorticity_confinement.epsilon", T::Number, 0.1, "m/s", 0, 1e3,
                     "confinement strength ε (paper Fig. 2: 0.1)"));
    p.push_back(leaf("effects.vorticity_confinement.walls_in_curl", T::Boolean, false, "", -inf, inf,
                     "whether wall samples enter ω = ∇×v with their velocity (default: fluid neighbors only, as "
                     "Macklin & Müller; with walls the wall's shear sheet is confined and drives fluid against a "
                     "moving wall)"));
    p.push_back(object("effects.no_slip_walls", T::OptionalObject,
                       "no-slip walls by ghost particles (Cummins & Rudman 1999; paper Section 6): fluid particles "
                       "within the support radius of a wall are mirrored across it with v = 2 v_wall − v_i and take "
                       "the wall samples' place in the viscous and micropolar terms (pressure keeps the samples)"));
    p.push_back(leaf("effects.no_slip_walls.boundary", T::Integer, 0, "", 0, 1e6,
                     "index in boundaries[] of the tank (a box with inside: true) whose faces are the walls"));
    p.push_back(object("effects.no_slip_walls.walls", T::ObjectArray,
                       "the no-slip faces (empty: every face of the box but an open top; the top then moves "
                       "with the box's lid_velocity)"));
    ParamSpec side = choice("effects.no_slip_walls.walls[].side", "", {"left", "right", "bottom", "top", "back", "front"},
                            "face of the box: left/right (min/max x), bottom/top (min/max y), back/front (min/max z, 3D)");
    side.defaultValue = Json();  // required
    p.push_back(side);
    p.push_back(vec("effects.no_slip_walls.walls[].velocity", Json::array({0, 0, 0}), "m/s",
                    "wall velocity, tangential to the face (the top must equal the box's lid_velocity)"));

    p.push_back(object("effects.emitter", T::OptionalObject,
                       "inflow: layers of particles enter through a rectangle (2D: a segment) at a given speed"));
    p.push_back(vec("effects.emitter.centre", Json(), "m", "centre of the inflow rectangle"));
    p.push_back(vec("effects.emitter.direction", Json::array({1, 0, 0}), "", "flow direction (normal of the rectangle)"));
    p.push_back(vec("effects.emitter.half_size", Json::array({0.1, 0.1}), "m",
                    "half extents along the rectangle's two in-plane axes (2D: the first only)"));
    p.push_back(leaf("effects.emitter.speed", T::Number, 1.0, "m/s", 0, 1e3, "inflow speed U", true));
    p.push_back(leaf("effects.emitter.start", T::Number, 0.0, "s", 0, 1e6, "emission starts"));
    p.push_back(leaf("effects.emitter.end", T::Number, 1e6, "s", 0, 1e6, "emission stops"));
    p.push_back(object("effects.sink", T::OptionalObject, "outflow: particles entering this box are removed and counted"));
    p.push_back(vec("effects.sink.min", Json(), "m", "lower corner"));
    p.push_back(vec("effects.sink.max", Json(), "m", "upper corner"));

    p.push_back(object("outputs", T::Object, "files written per frame"));
    p.push_back(leaf("outputs.checkpoint_every", T::Integer, 0, "steps", 0, 1e9,
                     "write a checkpoint every N steps into the output directory, keeping the last two (0: only when "
                     "SIGINT/SIGTERM stops the run); swirl run --checkpoint-every overrides it"));
    p.push_back(object("outputs.particles", T::OptionalObject, "particles as binary PLY, particles.0001.ply, ..."));
    p.push_back(choice("outputs.particles.format", "ply", {"ply"}, "file format"));
    p.push_back(object("outputs.bodies", T::OptionalObject,
                       "rigid bodies: bodies.csv (state and fluid force per frame) and bodies.0001.json (transforms)"));
    p.push_back(leaf("outputs.bodies.meshes", T::Boolean, false, "", -inf, inf,
                     "also each body's world-space mesh per frame, <name>.0001.obj"));
    p.push_back(object("outputs.energy", T::OptionalObject,
                       "energy.csv: kinetic, potential, micropolar rotational energy, enstrophy, bodies' work and the "
                       "bounded transfer's scale per frame (app/output/energy_writer.h)"));
    p.push_back(object("outputs.energy.region", T::OptionalObject,
                       "a box over which kinetic energy and mean |∇×v| are also written (e.g. the far third of a basin)"));
    p.push_back(vec("outputs.energy.region.min", Json(), "m", "lower corner"));
    p.push_back(vec("outputs.energy.region.max", Json(), "m", "upper corner"));
    // Probes (app/output/probes.h).
    p.push_back(object("outputs.probes", T::OptionalObject,
                       "pressure points, wave gauges and wall force sensors, each set sampled at its own rate into "
                       "probes_SET.csv and plotted (app/output/probes.h)"));
    p.push_back(leaf("outputs.probes.plot", T::Boolean, true, "", -inf, inf,
                     "draw probes_SET.png with gnuplot at the end of the run (when gnuplot is installed)"));
    p.push_back(leaf("outputs.probes.experiment", T::String, "", "", -inf, inf,
                     "CSV with a time_s column and columns named after probes, overlaid on the plots as points"));
    p.push_back(object("outputs.probes.pressure", T::OptionalObject, "pressure probes, probes_pressure.csv (Pa)"));
    p.push_back(leaf("outputs.probes.pressure.rate", T::Number, 200.0, "1/s", 0, 1e6, "samples per simulated second", true));
    p.push_back(object("outputs.probes.pressure.points", T::ObjectArray, "the probes"));
    p.push_back(leaf("outputs.probes.pressure.points[].name", T::String, Json(), "", -inf, inf, "column name in the CSV"));
    p.push_back(vec("outputs.probes.pressure.points[].position", Json(), "m", "a point in the fluid, or the centre of a wall sensor's face on the wall's surface"));
    p.push_back(vec("outputs.probes.pressure.points[].normal", Json::array({0, 0, 0}), "",
                    "a wall sensor's normal, out of the wall into the fluid (needed when size > 0)"));
    p.push_back(leaf("outputs.probes.pressure.points[].size", T::Number, 0.0, "m", 0, 1e3,
                     "> 0: a wall sensor reading the wall load over a face of this edge (segment in 2D, square in 3D); 0: a point in the fluid"));
    p.push_back(object("outputs.probes.gauges", T::OptionalObject, "wave gauges, probes_gauges.csv (m)"));
    p.push_back(leaf("outputs.probes.gauges.rate", T::Number, 100.0, "1/s", 0, 1e6, "samples per simulated second", true));
    p.push_back(object("outputs.probes.gauges.lines", T::ObjectArray, "the gauges: vertical lines"));
    p.push_back(leaf("outputs.probes.gauges.lines[].name", T::String, Json(), "", -inf, inf, "column name in the CSV"));
    p.push_back(vec("outputs.probes.gauges.lines[].position", Json(), "m", "the gauge's foot, the lowest point of its line"));
    p.push_back(leaf("outputs.probes.gauges.lines[].height", T::Number, Json(), "m", 0, 1e4,
                     "length of the line upwards; the gauge reads the water height above its foot", true));
    p.push_back(choice("outputs.probes.gauges.lines[].reading", "contiguous", {"contiguous", "highest"},
                       "contiguous: the water standing on the foot, up to the first dry point (spray above an air gap "
                       "is not counted, as on a wire gauge); highest: the highest wet point on the line"));
    p.push_back(object("outputs.probes.forces", T::OptionalObject,
                       "pressure force and moment on the boundary inside boxes, probes_forces.csv (N, N m; per metre in 2D)"));
    p.push_back(leaf("outputs.probes.forces.rate", T::Number, 200.0, "1/s", 0, 1e6, "samples per simulated second", true));
    p.push_back(object("outputs.probes.forces.regions", T::ObjectArray, "the boxes (a wall panel, a static body)"));
    p.push_back(leaf("outputs.probes.forces.regions[].name", T::String, Json(), "", -inf, inf, "column prefix in the CSV"));
    p.push_back(vec("outputs.probes.forces.regions[].min", Json(), "m", "lower corner"));
    p.push_back(vec("outputs.probes.forces.regions[].max", Json(), "m", "upper corner"));
    p.push_back(vec("outputs.probes.forces.regions[].moment_point", Json::array({0, 0, 0}), "m",
                    "the point moments are taken about"));
    // OpenVDB exports and previews (app/render/vdb_export.h, app/render/preview.h); SurfaceSettings repeats these defaults.
    p.push_back(object("outputs.vdb", T::OptionalObject,
                       "OpenVDB per frame, fluid.0001.vdb: level set `surface`, optional grids and points"));
    p.push_back(choice("outputs.vdb.surface_method", "zhu_bridson", {"zhu_bridson", "yu_turk", "spheres"},
                       "level set from the SPH field: distance to the kernel-weighted mean position (Zhu & Bridson "
                       "2005), flat on calm water; or a colour field of anisotropic kernels from the neighbours' "
                       "covariance (Yu & Turk 2013), sharper sheets and edges; or a union of particle spheres"));
    p.push_back(leaf("outputs.vdb.smoothing_radius", T::Number, 0.0, "m", 0, 10,
                     "zhu_bridson, yu_turk: kernel radius R of the weighted mean position and covariance (0: 4r, two "
                     "lattice spacings)"));
    p.push_back(leaf("outputs.vdb.anisotropy_ratio", T::Number, 4.0, "", 1, 16,
                     "yu_turk: k_r, a kernel's longest axis over its shortest at most (1: isotropic kernels)"));
    p.push_back(leaf("outputs.vdb.centre_smoothing", T::Number, 0.9, "", 0, 1,
                     "yu_turk: λ, each surface particle's kernel centred at x + λ (x̄ − x), x̄ its neighbours' "
                     "weighted mean (Laplacian smoothing of the surface layer)"));
    p.push_back(leaf("outputs.vdb.voxel_size", T::Number, 0.0, "m", 0, 10, "surface voxel size (0: the particle radius r)"));
    p.push_back(leaf("outputs.vdb.radius_scale", T::Number, 2.0, "", 1.5, 10,
                     "spheres of radius scale·r are unioned (≥ 1.75 closes the lattice gaps), then eroded so a flat "
                     "face lies r beyond the outer centres"));
    p.push_back(leaf("outputs.vdb.smoothing_iterations", T::Integer, 1, "", 0, 100,
                     "mean-curvature smoothing passes on the surface"));
    p.push_back(leaf("outputs.vdb.half_width", T::Number, 3.0, "voxels", 2, 100, "narrow-band half width of the level set"));
    p.push_back(leaf("outputs.vdb.clip_to_tanks", T::Boolean, true, "", -inf, inf,
                     "zhu_bridson, yu_turk: clip the surface to the tanks' inner faces, so water meets a wall where it is and "
                     "a calm pool keeps its depth"));
    p.push_back(leaf("outputs.vdb.velocity", T::Boolean, false, "", -inf, inf,
                     "add grid `vel` (Vec3, contravariant-relative): trilinear average of particle velocities"));
    p.push_back(leaf("outputs.vdb.omega", T::Boolean, false, "", -inf, inf,
                     "add grid `omega`: micropolar angular velocity (needs effects.micropolar)"));
    p.push_back(leaf("outputs.vdb.density", T::Boolean, false, "", -inf, inf,
                     "add fog grid `density`: particle mass per voxel over ρ0 (1 = full at rest density)"));
    p.push_back(leaf("outputs.vdb.field_voxel_size", T::Number, 0.0, "m", 0, 10,
                     "voxel size of vel, omega and density (0: the particle spacing 2r)"));
    p.push_back(leaf("outputs.vdb.points", T::Boolean, false, "", -inf, inf,
                     "add PointDataGrid `points`: P, v, omega, density, pscale (Houdini reads it natively)"));
    p.push_back(leaf("outputs.vdb.half_float", T::Boolean, false, "", -inf, inf,
                     "store the surface and vel, omega, density as 16-bit floats (OpenVDB's half-float files, as "
                     "Houdini's 16-bit option): 0.5-0.65 of the bytes of a large frame, each value rounded to 11 significant bits"));
    p.push_back(choice("outputs.vdb.compression", "auto", {"auto", "blosc", "none"},
                       "codec of the voxel values beyond OpenVDB's active mask: blosc (LZ4, OpenVDB's default), none, or "
                       "auto: Blosc where it saves at least a tenth of the grids' bytes (it halves a resting pool's file; on "
                       "a splash frame it would save 3.7 % for 7 % of the export's time)"));
    p.push_back(choice("outputs.vdb.mesh", "none", {"none", "ply", "obj"},
                       "surface mesh per frame (volumeToMesh): fluid_mesh.0001.ply (binary) or .obj"));
    p.push_back(leaf("outputs.vdb.mesh_adaptivity", T::Number, 0.0, "", 0, 1,
                     "mesh simplification in flat regions (0: every voxel face)"));
    p.push_back(object("outputs.preview", T::OptionalObject,
                       "shaded PNG of the surface per frame, preview.0001.png, and a contact sheet preview_sheet.png"));
    p.push_back(leaf("outputs.preview.width", T::Integer, 640, "px", 16, 8192, "image width"));
    p.push_back(leaf("outputs.preview.height", T::Integer, 360, "px", 16, 8192, "image height"));
    p.push_back(leaf("outputs.preview.frames", T::Boolean, true, "", -inf, inf,
                     "write a PNG per frame (false: only the contact sheet)"));
    p.push_back(leaf("outputs.preview.contact_sheet", T::Boolean, true, "", -inf, inf,
                     "write preview_sheet.png at the end of the run"));
    p.push_back(leaf("outputs.preview.sheet_columns", T::Integer, 4, "", 1, 64, "contact-sheet tiles per row"));
    p.push_back(leaf("outputs.preview.sheet_frames", T::Integer, 12, "", 1, 1000,
                     "most frames on the contact sheet, evenly spaced, first and last included"));
    p.push_back(leaf("outputs.preview.backdrop", T::Boolean, true, "", -inf, inf,
                     "draw the floor and far walls of the boundary's bounding box (a cut-away tank)"));
    p.push_back(object("outputs.preview.camera", T::Object, "pinhole camera"));
    p.push_back(vec("outputs.preview.camera.position", Json(), "m", "eye position"));
    p.push_back(vec("outputs.preview.camera.look_at", Json(), "m", "point at the centre of the picture"));
    p.push_back(vec("outputs.preview.camera.up", Json::array({0, 1, 0}), "", "up direction"));
    p.push_back(leaf("outputs.preview.camera.fov", T::Number, 45.0, "°", 1, 170, "vertical field of view"));
    return p;
}

std::string parentOf(const std::string& path) {
    const auto dot = path.rfind('.');
    if (dot == std::string::npos) return "";
    return path.substr(0, dot);
}
std::string keyOf(const std::string& path) {
    const auto dot = path.rfind('.');
    return dot == std::string::npos ? path : path.substr(dot + 1);
}

std::size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diag = up;
        }
    }
    return row[b.size()];
}

std::string typeName(const Json& v) {
    if (v.is_null()) return "null";
    if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
    if (v.is_number()) return "the number " + v.dump();
    if (v.is_string()) return "the string " + v.dump();
    if (v.is_array()) return "an array of " + std::to_string(v.size());
    return "an object";
}

std::string fmtNumber(double x) {
    std::ostringstream s;
    s << x;
    return s.str();
}

class Resolver {
public:
    Resolver(const std::string& file) : file_(file) {
        for (auto& s : sceneParameters()) byPath_[s.path] = &s;
        for (auto& s : sceneParameters()) children_[parentOf(s.path)].push_back(&s);
    }

    // `specPath`: registry path of this object ("" for the root); `jsonPath`: where it is in the file.
    Json object(const Json& in, const std::string& specPath, const std::string& jsonPath) {
        if (!in.is_object()) fail(jsonPath, "expected an object, got " + typeName(in));
        const auto& kids = children_[specPath];
        for (auto it = in.begin(); it != in.end(); ++it) {
            const std::string childSpec = specPath.empty() ? it.key() : specPath + "." + it.key();
            if (!byPath_.count(childSpec)) unknownKey(it.key(), kids, join(jsonPath, it.key()));
        }
        Json out = Json::object();
        // Keys the user wrote keep their order (effects run in scene order); defaults follow.
        for (auto it = in.begin(); it != in.end(); ++it) {
            const ParamSpec& s = *byPath_.at(specPath.empty() ? it.key() : specPath + "." + it.key());
            out[it.key()] = value(it.value(), s, join(jsonPath, it.key()));
        }
        for (const ParamSpec* s : kids) {
            const std::string key = keyOf(s->path);
            if (in.contains(key)) continue;
            switch (s->type) {
                case T::Object: out[key] = object(Json::object(), s->path, join(jsonPath, key)); break;
                case T::OptionalObject: break;
                case T::ObjectArray: out[key] = Json::array(); break;
                default:
                    if (s->defaultValue.is_null())
                        fail(join(jsonPath, key), "missing; expected " + describeExpected(*s));
                    out[key] = s->defaultValue;
            }
        }
        return out;
    }

private:
    Json value(const Json& v, const ParamSpec& s, const std::string& jsonPath) {
        switch (s.type) {
            case T::Object:
            case T::OptionalObject: return object(v, s.path, jsonPath);
            case T::ObjectArray: {
                if (!v.is_array()) fail(jsonPath, "expected an array of objects, got " + typeName(v));
                Json out = Json::array();
                for (std::size_t i = 0; i < v.size(); ++i)
                    out.push_back(object(v[i], s.path + "[]", jsonPath + "[" + std::to_string(i) + "]"));
                return out;
            }
            case T::Boolean:
                if (!v.is_boolean()) fail(jsonPath, "expected " + describeExpected(s) + ", got " + typeName(v));
                return v;
            case T::String:
                if (!v.is_string()) fail(jsonPath, "expected " + describeExpected(s) + ", got " + typeName(v));
                if (!s.choices.empty() &&
                    std::find(s.choices.begin(), s.choices.end(), v.get<std::string>()) == s.choices.end())
                    fail(jsonPath, "expected " + describeExpected(s) + ", got " + v.dump());
                return v;
            case T::Vector:
                if (!v.is_array() || v.size() < 2 || v.size() > 3 ||
                    !std::all_of(v.begin(), v.end(), [](const Json& e) { return e.is_number(); }))
                    fail(jsonPath, "expected " + describeExpected(s) + ", got " + typeName(v));
                for (auto& e : v)
                    if (!std::isfinite(e.get<double>())) fail(jsonPath, "expected finite numbers");
                return v;
            case T::Integer:
            case T::Number: {
                if (!v.is_number() || (s.type == T::Integer && !v.is_number_integer()))
                    fail(jsonPath, "expected " + describeExpected(s) + ", got " + typeName(v));
                const double x = v.get<double>();
                if (!std::isfinite(x) || x > s.max || x < s.min || (s.minExclusive && x <= s.min))
                    fail(jsonPath, "expected " + describeExpected(s) + ", got " + v.dump());
                return v;
            }
        }
        return v;
    }

    void unknownKey(const std::string& key, const std::vector<const ParamSpec*>& kids, const std::string& jsonPath) {
        std::string best;
        std::size_t bestD = 1000;
        std::string known;
        for (const ParamSpec* s : kids) {
            const std::string k = keyOf(s->path);
            known += (known.empty() ? "" : ", ") + k;
            const std::size_t d = editDistance(key, k);
            if (d < bestD) bestD = d, best = k;
        }
        std::string msg = "unknown key";
        if (!best.empty() && bestD <= std::max<std::size_t>(2, key.size() / 3)) msg += "; did you mean '" + best + "'?";
        if (!known.empty()) msg += " (known keys here: " + known + ")";
        fail(jsonPath, msg);
    }

    static std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }
    [[noreturn]] void fail(const std::string& jsonPath, const std::string& what) const {
        throw SceneError(file_ + ": " + (jsonPath.empty() ? "(top level)" : jsonPath) + ": " + what);
    }

    std::string file_;
    std::map<std::string, const ParamSpec*> byPath_;
    std::map<std::string, std::vector<const ParamSpec*>> children_;
};

}  // namespace

const std::vector<ParamSpec>& sceneParameters() {
    static const std::vector<ParamSpec> registry = buildRegistry();
    return registry;
}

std::string describeExpected(const ParamSpec& s) {
    std::string unit = s.unit.empty() ? "" : " " + s.unit;
    switch (s.type) {
        case T::Boolean: return "true or false";
        case T::String: {
            if (s.choices.empty()) return "a string";
            std::string c;
            for (auto& x : s.choices) c += (c.empty() ? "" : ", ") + ("\"" + x + "\"");
            return "one of " + c;
        }
        case T::Vector: return "an array of 2 or 3 numbers" + unit;
        case T::Object:
        case T::OptionalObject: return "an object";
        case T::ObjectArray: return "an array of objects";
        case T::Integer:
        case T::Number: {
            std::string kind = s.type == T::Integer ? "an integer" : "a number";
            const bool hasLo = s.min > -inf, hasHi = s.max < inf;
            if (!hasLo && !hasHi) return kind + unit;
            std::string lo = hasLo ? fmtNumber(s.min) : "-inf", hi = hasHi ? fmtNumber(s.max) : "inf";
            return kind + " in " + (s.minExclusive ? "(" : "[") + lo + ", " + hi + "]" + unit;
        }
    }
    return "";
}

Json resolveScene(const Json& scene, const std::string& file) {
    Resolver r(file);
    return r.object(scene, "", "");
}

std::string formatParameters(bool markdown) {
    std::string out = markdown ? "| parameter | expected | default | description |\n|---|---|---|---|\n" : "";
    for (const ParamSpec& s : sceneParameters()) {
        const bool container = s.type == ParamType::Object || s.type == ParamType::OptionalObject ||
                               s.type == ParamType::ObjectArray;
        const std::string def = container ? (s.type == ParamType::OptionalObject ? "(off unless named)" : "")
                                          : (s.defaultValue.is_null() ? "(required)" : s.defaultValue.dump());
        if (markdown) {
            out += "| `" + s.path + "` | " + describeExpected(s) + " | " + def + " | " + s.description + " |\n";
        } else {
            char cols[512];
            std::snprintf(cols, sizeof cols, "%-48s %-34s %-20s ", s.path.c_str(), describeExpected(s).c_str(),
                          def.c_str());
            out += cols + s.description + "\n";
        }
    }
    return out;
}

}  // namespace swirl
