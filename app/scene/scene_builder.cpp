// Resolved scene -> Simulation: settings, fluid lattice, wall samples and the named effects, in the
// order the scene lists them.
#include "app/scene/scene.h"

#include "coupling/rigid_coupling.h"
#include "fluid/boundary.h"
#include "fluid/effects/emitter.h"
#include "fluid/effects/gravity.h"
#include "fluid/effects/micropolar.h"
#include "fluid/effects/no_slip_walls.h"
#include "fluid/effects/viscosity.h"
#include "fluid/effects/vorticity_confinement.h"
#include "fluid/effects/xsph.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>

namespace swirl {

namespace {

struct Context {
    std::string file;
    int dimension;
    [[noreturn]] void fail(const std::string& path, const std::string& what) const {
        throw SceneError(file + ": " + path + ": " + what);
    }
    Vec3d vec(const Json& v, const std::string& path) const {
        if (dimension == 3 && v.size() != 3) fail(path, "expected 3 numbers in a 3D scene, got " + std::to_string(v.size()));
        if (dimension == 2 && v.size() == 3 && v[2].get<double>() != 0.0)
            fail(path, "a 2D scene lives in the z = 0 plane: give 2 numbers (or z = 0)");
        return Vec3d(v[0].get<double>(), v[1].get<double>(), v.size() == 3 ? v[2].get<double>() : 0.0);
    }
    Aabb box(const Json& o, const std::string& path) const {
        Aabb b{vec(o["min"], path + ".min"), vec(o["max"], path + ".max")};
        for (int a = 0; a < dimension; ++a)
            if (!(b.max[a] > b.min[a])) fail(path, "max must be greater than min in every coordinate");
        if (dimension == 2) b.min[2] = -1, b.max[2] = 1;  // 2D boxes are infinite slabs in z
        return b;
    }
    // Rotations and angular velocities: always 3 numbers; a 2D scene turns about z only.
    Vec3d axial(const Json& v, const std::string& path) const {
        if (v.size() != 3) fail(path, "expected 3 numbers [x, y, z], got " + std::to_string(v.size()));
        const Vec3d a(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
        if (dimension == 2 && (a.x() != 0 || a.y() != 0)) fail(path, "a 2D scene rotates about z only: give [0, 0, z]");
        return a;
    }
};

struct Wall {
    Aabb box;
    bool inside, openTop;
    Vec3d lidVelocity;
};

struct SampledWall {
    std::size_t first, count;  // boundary sample indices
    Aabb sampleBox;            // the box the samples lie on
};

// effects.no_slip_walls: the faces of one tank as mirror planes, and the flags of the Akinci samples on
// those faces (the ghosts take their place in the viscous terms).
std::unique_ptr<NoSlipWalls> makeNoSlipWalls(const Context& ctx, const Json& e, const std::string& path,
                                             const std::vector<Wall>& walls, const std::vector<SampledWall>& sampled,
                                             const ParticleStore& boundary) {
    const std::size_t k = std::size_t(e["boundary"].get<int>());
    if (walls.empty())
        ctx.fail(path + ".boundary", "no-slip walls are the faces of a box tank, and the scene has no boundaries");
    if (k >= walls.size())
        ctx.fail(path + ".boundary", "no boundaries[" + std::to_string(k) + "]: the scene has " +
                                         std::to_string(walls.size()) + " boundaries");
    const Wall& box = walls[k];
    const std::string boxPath = "boundaries[" + std::to_string(k) + "]";
    if (!box.inside)
        ctx.fail(path + ".boundary", boxPath + " is an obstacle (inside: false); no-slip walls need the tank the fluid is in");
    static const char* names[6] = {"left", "right", "bottom", "top", "back", "front"};
    struct Face {
        int side;  // index into names: axis = side / 2, max face if side is odd
        Vec3d velocity;
        std::string path;
    };
    std::vector<Face> faces;
    if (e["walls"].empty()) {
        for (int f = 0; f < 2 * ctx.dimension; ++f)
            if (!(f == 3 && box.openTop)) faces.push_back({f, f == 3 ? box.lidVelocity : Vec3d::Zero(), path});
    } else {
        for (std::size_t i = 0; i < e["walls"].size(); ++i) {
            const Json& w = e["walls"][i];
            const std::string wp = path + ".walls[" + std::to_string(i) + "]";
            const std::string side = w["side"].get<std::string>();
            const int f = int(std::find(names, names + 6, side) - names);
            if (f / 2 >= ctx.dimension) ctx.fail(wp + ".side", "a 2D scene has left, right, bottom and top walls; got \"" + side + "\"");
            for (const Face& other : faces)
                if (other.side == f) ctx.fail(wp + ".side", "the " + side + " wall is named twice (also " + other.path + ")");
            if (f == 3 && box.openTop) ctx.fail(wp + ".side", boxPath + " has an open top: there is no top wall");
            const Vec3d v = ctx.vec(w["velocity"], wp + ".velocity");
            if (v[f / 2] != 0)
                ctx.fail(wp + ".velocity", "a wall moves along its face: the " + std::string(1, "xyz"[f / 2]) +
                                               " component of the " + side + " wall's velocity must be 0, got " + w["velocity"].dump());
            if (f == 3 && v != box.lidVelocity)
                ctx.fail(wp + ".velocity", "the top wall is " + boxPath + "'s lid: its velocity must equal " + boxPath +
                                               ".lid_velocity (the lid samples and the ghosts must agree)");
            if (f != 3 && !v.isZero())
                ctx.fail(wp + ".velocity", "only the lid (top) moves: the wall samples of the other faces are at rest");
            faces.push_back({f, v, wp});
        }
    }
    NoSlipWallSettings ns;
    ns.replacedSamples.assign(boundary.size(), 0);
    const Vec3* xb = boundary.get<Vec3>("x").data();
    const SampledWall& sw = sampled[k];
    for (const Face& f : faces) {
        const int axis = f.side / 2;
        const bool maxFace = f.side % 2 == 1;
        ns.walls.push_back({axis, maxFace ? box.box.max[axis] : box.box.min[axis], maxFace ? -1 : 1, f.velocity});
        const double plane = maxFace ? sw.sampleBox.max[axis] : sw.sampleBox.min[axis];
        // The samples of this face lie on its plane (the sampler puts them there, up to float rounding).
        const double tol = 1e-6 * std::max(1.0, std::abs(plane));
        for (std::size_t b = sw.first; b < sw.first + sw.count; ++b)
            if (std::abs(double(xb[b][axis]) - plane) <= tol) ns.replacedSamples[b] = 1;
    }
    return std::make_unique<NoSlipWalls>(std::move(ns));
}

}  // namespace

BuiltScene buildScene(const Json& scene, const std::string& file) {
    const Json& sim = scene["simulation"];
    Context ctx{file, sim["dimension"].get<int>()};

    FluidSettings fs;
    fs.dimension = ctx.dimension;
    fs.particleRadius = sim["particle_radius"].get<double>();
    fs.restDensity = scene["fluid"]["density"].get<double>();
    fs.sortEvery = sim["sort_every"].get<int>();
    const Json& ts = sim["time_step"];
    fs.timeStep.cflFactor = ts["cfl"].get<double>();
    fs.timeStep.minStep = ts["min"].get<double>();
    fs.timeStep.maxStep = ts["max"].get<double>();
    fs.timeStep.viscousFactor = ts["viscous"].get<double>();
    if (fs.timeStep.minStep > fs.timeStep.maxStep)
        ctx.fail("simulation.time_step", "min (" + ts["min"].dump() + " s) is larger than max (" + ts["max"].dump() + " s)");
    const Json& ps = sim["pressure"];
    fs.pressure.iteration = ps["iteration"].get<std::string>() == "jacobi" ? PressureIteration::Jacobi
                                                                            : PressureIteration::ConjugateGradient;
    fs.pressure.maxDensityErrorPercent = ps["max_density_error_percent"].get<double>();
    fs.pressure.maxDivergenceErrorPercent = ps["max_divergence_error_percent"].get<double>();
    fs.pressure.minIterations = ps["min_iterations"].get<int>();
    fs.pressure.maxIterations = ps["max_iterations"].get<int>();
    fs.pressure.divergenceSolve = ps["divergence_solver"].get<bool>();
    fs.pressure.minDivergenceIterations = ps["min_divergence_iterations"].get<int>();
    fs.pressure.maxDivergenceIterations = ps["max_divergence_iterations"].get<int>();
    fs.pressure.warmStartFactor = ps["warm_start"].get<double>();
    fs.pressure.stopOnCompressionOnly = ps["cg_stop_on_compression"].get<bool>();
    fs.pressure.implicitBodies = ps["implicit_bodies"].get<bool>();
    if (fs.pressure.minIterations > fs.pressure.maxIterations)
        ctx.fail("simulation.pressure.min_iterations", "is larger than max_iterations");
    if (fs.pressure.minDivergenceIterations > fs.pressure.maxDivergenceIterations)
        ctx.fail("simulation.pressure.min_divergence_iterations", "is larger than max_divergence_iterations");

    const double r = fs.particleRadius, spacing = fs.spacing();

    // Tanks and obstacles.
    std::vector<Wall> walls;
    for (std::size_t i = 0; i < scene["boundaries"].size(); ++i) {
        const Json& b = scene["boundaries"][i];
        const std::string path = "boundaries[" + std::to_string(i) + "]";
        const Vec3d lid = ctx.vec(b["lid_velocity"], path + ".lid_velocity");
        if (lid[1] != 0) ctx.fail(path + ".lid_velocity", "a lid slides along its plane: the y component must be 0");
        if (!lid.isZero() && (b["open_top"].get<bool>() || !b["inside"].get<bool>()))
            ctx.fail(path + ".lid_velocity", "only a closed tank (inside: true, open_top: false) has a lid");
        walls.push_back({ctx.box(b, path), b["inside"].get<bool>(), b["open_top"].get<bool>(), lid});
    }

    // Rigid bodies: an effect like the others, built only when the scene has bodies (no Bullet world
    // otherwise). Built before the fluid so that lattice points inside bodies can be removed.
    std::unique_ptr<RigidCoupling> rigid;
    const Json& bodies = scene["rigid_bodies"];
    if (!bodies.empty()) {
        RigidWorldSettings ws;
        ws.dimension = ctx.dimension;
        ws.particleRadius = r;
        ws.restDensity = fs.restDensity;
        ws.substeps = sim["rigid_substeps"].get<int>();
        ws.contactGap = sim["rigid_contact_gap"].get<double>() * fs.spacing();
        ws.gravity = scene["effects"].contains("gravity") ? ctx.vec(scene["effects"]["gravity"]["g"], "effects.gravity.g")
                                                          : Vec3d::Zero();
        for (const Wall& w : walls) ws.walls.push_back({w.box, w.inside, w.openTop});
        std::vector<RigidBodySettings> specs;
        std::set<std::string> names;
        const std::filesystem::path sceneDir = std::filesystem::path(file).parent_path();
        for (std::size_t i = 0; i < bodies.size(); ++i) {
            const Json& b = bodies[i];
            const std::string path = "rigid_bodies[" + std::to_string(i) + "]";
            RigidBodySettings rb;
            rb.name = b["name"].get<std::string>();
            if (rb.name.empty()) ctx.fail(path + ".name", "a body needs a non-empty name");
            if (!names.insert(rb.name).second) ctx.fail(path + ".name", "two bodies are named '" + rb.name + "'");
            const std::string shape = b["shape"].get<std::string>();
            rb.shape = shape == "box" ? BodyShape::Box : shape == "sphere" ? BodyShape::Sphere
                     : shape == "cylinder" ? BodyShape::Cylinder : shape == "plane" ? BodyShape::Plane : BodyShape::Mesh;
            if (rb.shape == BodyShape::Plane) {
                const Json& size = b["size"];
                rb.halfExtents = Vec3d(0.5 * size[0].get<double>(), 0, size.size() > 2 ? 0.5 * size[2].get<double>() : 0.5);
            }
            if (rb.shape == BodyShape::Box) {
                // In 2D the depth is 1 m whatever a third number says (the default has one).
                const Json& size = b["size"];
                if (ctx.dimension == 3 && size.size() != 3) ctx.fail(path + ".size", "expected 3 edge lengths in a 3D scene");
                for (int a = 0; a < ctx.dimension; ++a) rb.halfExtents[a] = 0.5 * size[a].get<double>();
            }
            rb.radius = b["radius"].get<double>();
            rb.halfHeight = 0.5 * b["height"].get<double>();
            if (rb.shape == BodyShape::Mesh) {
                const std::string mesh = b["mesh"].get<std::string>();
                if (mesh.empty()) ctx.fail(path + ".mesh", "a \"mesh\" body needs a mesh file");
                const std::filesystem::path mp(mesh);
                rb.meshFile = (mp.is_absolute() ? mp : sceneDir / mp).lexically_normal().string();
                // Named here, with the JSON path; the loader's own errors (unreadable, no triangles) follow below.
                std::error_code ec;
                const auto status = std::filesystem::status(rb.meshFile, ec);
                if (!std::filesystem::exists(status))
                    ctx.fail(path + ".mesh", "mesh file " + rb.meshFile + " not found (paths are relative to the scene file)");
                if (!std::filesystem::is_regular_file(status))
                    ctx.fail(path + ".mesh", rb.meshFile + " is not a regular file; expected a mesh file");
            } else if (!b["mesh"].get<std::string>().empty()) {
                ctx.fail(path + ".mesh", "only bodies with shape \"mesh\" take a mesh file (this one is a " + shape + ")");
            }
            rb.scale = b["scale"].get<double>();
            rb.position = ctx.vec(b["position"], path + ".position");
            rb.rotation = rotationFromEulerDegrees(ctx.axial(b["rotation"], path + ".rotation"));
            const std::string type = b["type"].get<std::string>();
            rb.motion = type == "static" ? BodyMotion::Static : type == "dynamic" ? BodyMotion::Dynamic
                      : type == "kinematic" ? BodyMotion::Kinematic : BodyMotion::Motor;
            rb.density = b["density"].get<double>();
            rb.mass = b["mass"].get<double>();
            rb.friction = b["friction"].get<double>();
            rb.restitution = b["restitution"].get<double>();
            rb.linearVelocity = ctx.vec(b["velocity"], path + ".velocity");
            rb.angularVelocity = ctx.axial(b["angular_velocity"], path + ".angular_velocity");
            rb.surfaceInset = b["surface_offset"].get<double>();
            const Json& keyframes = b["path"];
            if (!keyframes.empty() && type != "kinematic") ctx.fail(path + ".path", "only kinematic bodies follow a path");
            for (std::size_t k = 0; k < keyframes.size(); ++k) {
                const std::string kp = path + ".path[" + std::to_string(k) + "]";
                const double t = keyframes[k]["time"].get<double>();
                if (!rb.path.empty() && !(t > rb.path.back().first)) ctx.fail(kp + ".time", "keyframe times must increase");
                rb.path.emplace_back(t, ctx.vec(keyframes[k]["position"], kp + ".position"));
            }
            if (!rb.path.empty() && !rb.linearVelocity.isZero())
                ctx.fail(path + ".velocity", "a kinematic body follows either a path or a velocity, not both");
            if (b.contains("motor")) {
                if (type != "motor") ctx.fail(path + ".motor", "only bodies of type \"motor\" take a motor block");
                const Json& m = b["motor"];
                rb.motor.axis = ctx.vec(m["axis"], path + ".motor.axis");
                if (!(rb.motor.axis.norm() > 0)) ctx.fail(path + ".motor.axis", "the axis must not be zero");
                rb.motor.rpm = m["rpm"].get<double>();
                rb.motor.maxTorque = m["max_torque"].get<double>();
            }
            if (ctx.dimension == 2 && type == "motor") rb.motor.axis = Vec3d::UnitZ();
            specs.push_back(rb);
        }
        try {
            rigid = std::make_unique<RigidCoupling>(ws, specs);
        } catch (const BodyError& e) {
            // The coupling checks the bodies (validateBodySettings). A value it refuses is named by its JSON
            // path; a body it cannot build from valid values (its mesh file, too small to sample) also by the
            // coupling's message, which names the body.
            std::string where = "rigid_bodies[" + std::to_string(e.body) + "]";
            switch (e.setting) {
                case BodyError::Setting::Shape: where += ".shape"; break;
                case BodyError::Setting::Size: where += ".size"; break;
                case BodyError::Setting::Motion: where += ".type"; break;
                case BodyError::Setting::Mass: break;  // density or mass
                case BodyError::Setting::None:
                    if (specs[e.body].shape == BodyShape::Mesh) where += ".mesh";
                    break;
            }
            throw SceneError(file + ": " + where + ": " + (e.setting == BodyError::Setting::None ? e.what() : e.problem));
        }
    }

    // A particle must not start in a wall: at least r/2 inside a tank, at least r/2 outside an obstacle.
    auto startsInWall = [&](const Wall& w, const Vec3d& p) {
        if (!w.inside) return w.box.expanded(0.5 * r).contains(p);
        Aabb interior = w.box.expanded(-0.5 * r);
        if (w.openTop) interior.max[1] = 1e300;
        return !interior.contains(p);
    };

    // Fluid lattice: particle centres at min + r + 2r·k, as many as fit in the block.
    std::vector<Vec3> x, v;
    std::size_t removed = 0, insideBodies = 0;
    const Json& blocks = scene["fluid"]["blocks"];
    if (blocks.empty()) ctx.fail("fluid.blocks", "the scene has no fluid block; add one with min and max corners");
    Aabb bounds;
    bool haveBounds = false;
    for (std::size_t bi = 0; bi < blocks.size(); ++bi) {
        const std::string path = "fluid.blocks[" + std::to_string(bi) + "]";
        const Aabb blk = ctx.box(blocks[bi], path);
        const Vec3d vel = ctx.vec(blocks[bi]["velocity"], path + ".velocity");
        if (haveBounds) bounds.extend(blk); else bounds = blk, haveBounds = true;
        int n[3] = {1, 1, 1};
        for (int a = 0; a < ctx.dimension; ++a) n[a] = int(std::floor((blk.max[a] - blk.min[a]) / spacing + 1e-6));
        if (std::size_t(n[0]) * n[1] * n[2] == 0 || n[0] == 0 || n[1] == 0 || n[2] == 0)
            ctx.fail(path, "the block is thinner than one particle diameter (2r = " + std::to_string(spacing) + " m)");
        if (double(n[0]) * n[1] * n[2] > 4.0e9) ctx.fail(path, "the block holds more than 4e9 particles");
        for (int i = 0; i < n[0]; ++i)
            for (int j = 0; j < n[1]; ++j)
                for (int k = 0; k < n[2]; ++k) {
                    Vec3d p(blk.min[0] + r + i * spacing, blk.min[1] + r + j * spacing,
                            ctx.dimension == 3 ? blk.min[2] + r + k * spacing : 0.0);
                    bool keep = true;
                    for (const Wall& w : walls) keep &= !startsInWall(w, p);
                    if (!keep) {
                        ++removed;
                        continue;
                    }
                    // At least r/2 clear of a body's surface, as for walls.
                    if (rigid && rigid->overlapsBody(p, 0.5 * r)) {
                        ++insideBodies;
                        continue;
                    }
                    x.push_back(p.cast<Real>());
                    v.push_back(vel.cast<Real>());
                }
    }
    if (x.empty())
        ctx.fail("fluid.blocks", "every fluid particle lies inside a wall, obstacle or body; nothing to simulate");

    // Domain: given, or everything the scene contains plus 4r.
    bool closedDomain = true;
    if (sim.contains("domain")) {
        fs.domain = ctx.box(sim["domain"], "simulation.domain");
        for (std::size_t bi = 0; bi < blocks.size(); ++bi) {
            const std::string path = "fluid.blocks[" + std::to_string(bi) + "]";
            const Aabb blk = ctx.box(blocks[bi], path);
            Aabb inDomain = fs.domain;
            if (ctx.dimension == 2) inDomain.min[2] = -1, inDomain.max[2] = 1;
            if (!inDomain.contains(blk.min) || !inDomain.contains(blk.max))
                ctx.fail(path, "the block must lie inside simulation.domain (the region the fluid must stay in)");
        }
    } else {
        // Closed when every block lies inside a tank with a lid: the fluid then cannot leave but through a wall.
        for (std::size_t bi = 0; bi < blocks.size(); ++bi) {
            const Aabb blk = ctx.box(blocks[bi], "fluid.blocks[" + std::to_string(bi) + "]");
            bool enclosed = false;
            for (const Wall& w : walls)
                enclosed |= w.inside && !w.openTop && w.box.contains(blk.min) && w.box.contains(blk.max);
            closedDomain &= enclosed;
        }
        for (const Wall& w : walls) bounds.extend(w.box);
        fs.domain = bounds.expanded(4 * r);
    }
    if (ctx.dimension == 2) fs.domain.min[2] = -fs.supportRadius(), fs.domain.max[2] = fs.supportRadius();

    BuiltScene out;
    out.name = scene["name"].get<std::string>();
    out.endTime = sim["end_time"].get<double>();
    out.fps = sim["fps"].get<double>();
    out.writeParticles = scene["outputs"].contains("particles");
    out.outputs = scene["outputs"];
    out.removedFluidParticles = removed;
    out.closedDomain = closedDomain;
    out.removedInsideBodies = insideBodies;
    out.writeBodies = scene["outputs"].contains("bodies");
    out.writeBodyMeshes = out.writeBodies && scene["outputs"]["bodies"]["meshes"].get<bool>();
    out.checkpointEvery = scene["outputs"]["checkpoint_every"].get<long>();
    out.writeEnergy = scene["outputs"].contains("energy");
    if (out.writeEnergy && scene["outputs"]["energy"].contains("region"))
        out.energy.region = ctx.box(scene["outputs"]["energy"]["region"], "outputs.energy.region");
    out.simulation = std::make_unique<Simulation>(fs);
    Simulation& s = *out.simulation;
    s.addFluidParticles(x, v);

    const double offset = akinciWallOffset(r, ctx.dimension);
    std::vector<SampledWall> sampled;
    for (const Wall& w : walls) {
        // Samples sit `offset` beyond the surface on the solid side: outward for a tank, inward for an obstacle.
        BoxWall bw{w.inside ? w.box.expanded(offset) : w.box.expanded(-offset), w.openTop && w.inside};
        for (int a = 0; a < ctx.dimension; ++a)
            if (bw.box.max[a] <= bw.box.min[a]) bw.box = w.box;  // thinner than 2·offset: sample the surface
        const std::vector<Vec3> samples = sampleBoxSurface(bw, spacing, ctx.dimension);
        std::vector<Vec3> velocities(samples.size(), Vec3::Zero());
        for (std::size_t k = 0; k < samples.size(); ++k)
            if (samples[k][1] >= Real(bw.box.max[1] - 1e-6)) velocities[k] = w.lidVelocity.cast<Real>();
        sampled.push_back({s.addBoundaryParticles(samples, velocities), samples.size(), bw.box});
    }
    if (rigid) rigid->addBoundaryParticles(s);

    // Effects, in the order the scene names them.
    for (auto it = scene["effects"].begin(); it != scene["effects"].end(); ++it) {
        const std::string path = "effects." + it.key();
        if (it.key() == "gravity")
            s.addEffect(std::make_unique<Gravity>(ctx.vec(it.value()["g"], path + ".g")));
        else if (it.key() == "xsph")
            s.addEffect(std::make_unique<Xsph>(it.value()["epsilon"].get<double>()));
        else if (it.key() == "viscosity")
            s.addEffect(std::make_unique<Viscosity>(it.value()["nu"].get<double>()));
        else if (it.key() == "vorticity_confinement") {
            VorticityConfinementSettings vs;
            vs.epsilon = it.value()["epsilon"].get<double>();
            vs.wallsInCurl = it.value()["walls_in_curl"].get<bool>();
            s.addEffect(std::make_unique<VorticityConfinement>(vs));
        }
        else if (it.key() == "emitter") {
            const Json& e = it.value();
            EmitterSettings es;
            es.centre = ctx.vec(e["centre"], path + ".centre");
            es.direction = ctx.vec(e["direction"], path + ".direction");
            if (!(es.direction.norm() > 0)) ctx.fail(path + ".direction", "the direction must not be zero");
            const Json& hs = e["half_size"];
            es.halfExtents = Vec3d(hs[0].get<double>(), hs.size() > 1 ? hs[1].get<double>() : 0.0, 0);
            if (!(es.halfExtents.x() >= r) || (ctx.dimension == 3 && !(es.halfExtents.y() >= r)))
                ctx.fail(path + ".half_size", "the inflow must be at least one particle (2r) wide");
            es.speed = e["speed"].get<double>();
            es.startTime = e["start"].get<double>();
            es.endTime = e["end"].get<double>();
            if (!(es.endTime > es.startTime)) ctx.fail(path + ".end", "must be later than start");
            s.addEffect(std::make_unique<Emitter>(es, sim["end_time"].get<double>()));
        } else if (it.key() == "sink") {
            s.addEffect(std::make_unique<Sink>(ctx.box(it.value(), path)));
        } else if (it.key() == "no_slip_walls") {
            s.addEffect(makeNoSlipWalls(ctx, it.value(), path, walls, sampled, s.boundary()));
        } else if (it.key() == "micropolar") {
            const Json& mp = it.value();
            MicropolarSettings ms;
            ms.transferCoefficient = mp["transfer"].get<double>();
            ms.microinertia = mp["inertia"].get<double>();
            ms.omegaSmoothing = mp["omega_xsph"].get<double>();
            ms.viscosity = mp["viscosity"].get<double>();
            ms.rotationalViscosity = mp["rotational_viscosity"].get<double>();
            ms.torque = ctx.vec(mp["torque"], path + ".torque");
            ms.mode = mp["mode"].get<std::string>() == "paper" ? MicropolarMode::Paper : MicropolarMode::Bounded;
            ms.curl = mp["curl"].get<std::string>() == "difference" ? MicropolarCurl::Difference : MicropolarCurl::Symmetric;
            ms.wallsInCurl = mp["walls_in_curl"].get<bool>();
            ms.restitution = mp["restitution"].get<double>();
            // Second law (paper Section 3.2): μ ≥ 0 and μ_t ≥ −μ.
            if (ms.transferCoefficient < -ms.viscosity)
                ctx.fail(path + ".transfer", "the second law of thermodynamics needs transfer ≥ −viscosity (ν_t ≥ −ν); got ν_t = " +
                                                 mp["transfer"].dump() + " m²/s with ν = " + mp["viscosity"].dump() + " m²/s");
            if (ms.viscosity > 0 && scene["effects"].contains("viscosity"))
                ctx.fail(path + ".viscosity", "ν is set both here and in effects.viscosity; set it in one place");
            s.addEffect(std::make_unique<Micropolar>(ms));
        }
    }
    // Rigid coupling runs after the other effects in each stage it joins (it reads what they recorded).
    if (rigid) {
        out.rigid = rigid.get();
        s.addEffect(std::move(rigid));
    }
    s.initialize();
    return out;
}

}  // namespace swirl
