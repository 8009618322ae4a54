// Resolved scene -> Simulation: settings, fluid lattice, wall samples and the named effects, in the
// order the scene lists them.
#include "app/scene/scene.h"
#include "app/scene/speed_scale.h"

#include "coupling/rigid_coupling.h"
#include "fluid/boundary.h"
#include "fluid/effects/emitter.h"
#include "fluid/effects/gravity.h"
#include "fluid/effects/micropolar.h"
#include "fluid/effects/no_slip_walls.h"
#include "fluid/effects/pressure_average.h"
#include "fluid/effects/viscosity.h"
#include "fluid/effects/vorticity_confinement.h"
#include "fluid/effects/wall_loads.h"
#include "fluid/effects/xsph.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include <tbb/parallel_for.h>

namespace swirl {

namespace {

struct Context {
    std::string file;
    int dimension;
    [[noreturn]] void fail(const std::string& path, const std::string& what) const {
        throw SceneError(file + ": " + path + ": " + what);
    }
    // Points, velocities, accelerations and directions. In 2D, [x, y] or [x, y, 0]: a third number is
    // allowed but must be 0, since every default of the registry is written with three numbers
    // ("g": [0, -9.81, 0]) and a resolved 2D scene carries them; a non-zero z would be dropped silently.
    Vec3d vec(const Json& v, const std::string& path) const {
        if (dimension == 3 && v.size() != 3) fail(path, "expected 3 numbers in a 3D scene, got " + std::to_string(v.size()));
        if (dimension == 2 && v.size() == 3 && v[2].get<double>() != 0.0)
            fail(path, "a 2D scene lives in the z = 0 plane: z must be 0 in 2D, got " + v.dump() + " (give 2 numbers [x, y])");
        return Vec3d(v[0].get<double>(), v[1].get<double>(), v.size() == 3 ? v[2].get<double>() : 0.0);
    }
    Aabb box(const Json& o, const std::string& path) const {
        Aabb b{vec(o["min"], path + ".min"), vec(o["max"], path + ".max")};
        for (int a = 0; a < dimension; ++a)
            if (!(b.max[a] > b.min[a])) fail(path, "max must be greater than min in every coordinate");
        if (dimension == 2) b.min[2] = -1, b.max[2] = 1;  // 2D boxes are infinite slabs in z
        return b;
    }
    // Rotations, angular velocities and torques: always 3 numbers; a 2D scene turns about z only.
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

// simulation.*: resolution, time stepping and the pressure solver (the domain comes with the fluid).
FluidSettings readSimulationSettings(const Context& ctx, const Json& scene) {
    const Json& sim = scene["simulation"];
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
    const std::string iteration = ps["iteration"].get<std::string>();
    fs.pressure.iteration = iteration == "jacobi"       ? PressureIteration::Jacobi
                            : iteration == "bounded_cg" ? PressureIteration::BoundedConjugateGradient
                                                        : PressureIteration::ConjugateGradient;
    fs.pressure.maxDensityErrorPercent = ps["max_density_error_percent"].get<double>();
    fs.pressure.maxDivergenceErrorPercent = ps["max_divergence_error_percent"].get<double>();
    fs.pressure.minIterations = ps["min_iterations"].get<int>();
    fs.pressure.maxIterations = ps["max_iterations"].get<int>();
    fs.pressure.divergenceSolve = ps["divergence_solver"].get<bool>();
    fs.pressure.minDivergenceIterations = ps["min_divergence_iterations"].get<int>();
    fs.pressure.maxDivergenceIterations = ps["max_divergence_iterations"].get<int>();
    fs.pressure.warmStartFactor = ps["warm_start"].get<double>();
    fs.pressure.divergenceWarmStartFactor = ps["divergence_warm_start"].get<double>();
    fs.pressure.boundedWarmStartFactor = ps["bounded_warm_start"].get<double>();
    fs.pressure.stopOnCompressionOnly = ps["cg_stop_on_compression"].get<bool>();
    fs.pressure.implicitBodies = ps["implicit_bodies"].get<bool>();
    if (fs.pressure.minIterations > fs.pressure.maxIterations)
        ctx.fail("simulation.pressure.min_iterations", "is larger than max_iterations");
    if (fs.pressure.minDivergenceIterations > fs.pressure.maxDivergenceIterations)
        ctx.fail("simulation.pressure.min_divergence_iterations", "is larger than max_divergence_iterations");
    return fs;
}

// boundaries[]: tanks and obstacles.
std::vector<Wall> readBoundaries(const Context& ctx, const Json& scene) {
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
    return walls;
}

// rigid_bodies[i] at `path`: one body's settings, its JSON checked; `names` collects the names so far.
RigidBodySettings readBody(const Context& ctx, const Json& b, const std::string& path,
                           const std::filesystem::path& sceneDir, std::set<std::string>& names) {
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
        if (ctx.dimension == 3) {  // in 2D the hinge turns about z whatever the axis says (below)
            rb.motor.axis = ctx.vec(m["axis"], path + ".motor.axis");
            if (!(rb.motor.axis.norm() > 0)) ctx.fail(path + ".motor.axis", "the axis must not be zero");
        }
        rb.motor.rpm = m["rpm"].get<double>();
        rb.motor.maxTorque = m["max_torque"].get<double>();
    }
    if (ctx.dimension == 2 && type == "motor") rb.motor.axis = Vec3d::UnitZ();
    return rb;
}

// The coupling checks the bodies (validateBodySettings). A value it refuses is named by its JSON path; a body it
// cannot build from valid values (its mesh file, too small to sample) also by the coupling's message, which
// names the body.
[[noreturn]] void throwBodyError(const std::string& file, const BodyError& e, const std::vector<RigidBodySettings>& specs) {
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

// rigid_bodies[]: the Bullet world and its bodies (null without bodies). Rigid bodies are an effect like the
// others, built only when the scene has bodies (no Bullet world otherwise), and before the fluid so that lattice
// points inside bodies can be removed.
std::unique_ptr<RigidCoupling> readBodies(const Context& ctx, const Json& scene, const FluidSettings& fs,
                                          const std::vector<Wall>& walls) {
    const Json& bodies = scene["rigid_bodies"];
    if (bodies.empty()) return nullptr;
    const Json& sim = scene["simulation"];
    RigidWorldSettings ws;
    ws.dimension = ctx.dimension;
    ws.particleRadius = fs.particleRadius;
    ws.restDensity = fs.restDensity;
    ws.substeps = sim["rigid_substeps"].get<int>();
    ws.contactGap = sim["rigid_contact_gap"].get<double>() * fs.spacing();
    ws.gravity = scene["effects"].contains("gravity") ? ctx.vec(scene["effects"]["gravity"]["g"], "effects.gravity.g")
                                                      : Vec3d::Zero();
    for (const Wall& w : walls) ws.walls.push_back({w.box, w.inside, w.openTop});
    std::vector<RigidBodySettings> specs;
    std::set<std::string> names;
    const std::filesystem::path sceneDir = std::filesystem::path(ctx.file).parent_path();
    for (std::size_t i = 0; i < bodies.size(); ++i)
        specs.push_back(readBody(ctx, bodies[i], "rigid_bodies[" + std::to_string(i) + "]", sceneDir, names));
    try {
        return std::make_unique<RigidCoupling>(ws, specs);
    } catch (const BodyError& e) {
        throwBodyError(ctx.file, e, specs);
    }
}

// A particle must not start in a wall: at least r/2 inside a tank, at least r/2 outside an obstacle.
bool startsInWall(const Wall& w, const Vec3d& p, double r) {
    if (!w.inside) return w.box.expanded(0.5 * r).contains(p);
    Aabb interior = w.box.expanded(-0.5 * r);
    if (w.openTop) interior.max[1] = 1e300;
    return !interior.contains(p);
}

enum class WallRemoval { None, OutsideTank, InsideWall };

// Why walls leave out a lattice point: it lies outside a tank's box (the block reaches beyond the tank),
// or in a tank's wall layer (closer than r/2 to its face) or in an obstacle. The point is left out exactly
// when startsInWall says so for some wall; this only names the reason.
WallRemoval wallRemoval(const std::vector<Wall>& walls, const Vec3d& p, double r) {
    WallRemoval why = WallRemoval::None;
    for (const Wall& w : walls) {
        Aabb tank = w.box;
        if (w.openTop) tank.max[1] = 1e300;
        if (w.inside && !tank.contains(p)) return WallRemoval::OutsideTank;
        if (startsInWall(w, p, r)) why = WallRemoval::InsideWall;
    }
    return why;
}

// One block's lattice: particle centres at min + r + 2r·k, k = 0 .. n - 1 along each axis (n = 1 in z in 2D).
struct BlockLattice {
    Aabb box;
    int n[3] = {1, 1, 1};
    Vec3d point(const int k[3], double r, double spacing, int dimension) const {
        return Vec3d(box.min[0] + r + k[0] * spacing, box.min[1] + r + k[1] * spacing,
                     dimension == 3 ? box.min[2] + r + k[2] * spacing : 0.0);
    }
};

// Overlapping blocks fill their union: a lattice point of a later block is left out when a lattice point
// of an earlier block (kept or removed) lies closer than 0.9 · 2r. On a shared lattice (corners a whole
// number of spacings apart) that drops exactly the points both blocks have, up to rounding. Blocks on
// different lattices are not refused: whether two blocks share a lattice depends on the particle radius
// (offsets of 0.1 m share the lattice at r = 0.01 but not at r = 0.02), and a scene should not break under
// --set simulation.particle_radius. 0.9 lies above √3/2 ≈ 0.87, the farthest a point inside an earlier
// block's lattice can be from its nearest lattice point, so no later point doubles the density inside
// it; and below 1, so that blocks that only touch keep their neighbours one spacing apart, as before.
bool coveredByEarlierBlock(const std::vector<BlockLattice>& earlier, const Vec3d& p, double r, double spacing,
                           int dimension) {
    const double reach = 0.9 * spacing;
    for (const BlockLattice& b : earlier) {
        int k[3] = {0, 0, 0};
        for (int a = 0; a < dimension; ++a)  // the nearest lattice point is the nearest along each axis
            k[a] = int(std::clamp<long>(std::lround((p[a] - b.box.min[a] - r) / spacing), 0, b.n[a] - 1));
        if ((b.point(k, r, spacing, dimension) - p).squaredNorm() < reach * reach) return true;
    }
    return false;
}

// The fluid's starting particles, and the lattice points left out.
struct FluidLattice {
    std::vector<Vec3> x, v;
    std::size_t outsideTanks = 0;  // outside the tanks
    std::size_t insideWalls = 0;   // in a tank's wall layer or in an obstacle
    std::size_t insideBodies = 0;  // inside rigid bodies
    Aabb bounds;                   // of the blocks
};

// The lattice points of one plane k[0] = i of `block` that no earlier block covers and that start clear of
// walls and bodies, appended to `out` (its counts too).
void addPlane(const Context& ctx, const BlockLattice& block, int i, const Vec3d& velocity,
              const std::vector<BlockLattice>& overlapping, const std::vector<Wall>& walls, const RigidCoupling* rigid,
              double r, double spacing, FluidLattice& out) {
    int k[3] = {i, 0, 0};
    for (k[1] = 0; k[1] < block.n[1]; ++k[1])
        for (k[2] = 0; k[2] < block.n[2]; ++k[2]) {
            const Vec3d p = block.point(k, r, spacing, ctx.dimension);
            if (!overlapping.empty() && coveredByEarlierBlock(overlapping, p, r, spacing, ctx.dimension)) continue;
            const WallRemoval why = wallRemoval(walls, p, r);
            if (why != WallRemoval::None) {
                ++(why == WallRemoval::OutsideTank ? out.outsideTanks : out.insideWalls);
                continue;
            }
            // At least r/2 clear of a body's surface, as for walls.
            if (rigid && rigid->overlapsBody(p, 0.5 * r)) {
                ++out.insideBodies;
                continue;
            }
            out.x.push_back(p.cast<Real>());
            out.v.push_back(velocity.cast<Real>());
        }
}

// Adds the lattice points of `block` that no earlier block covers and that start clear of walls and bodies.
// The planes are tested in parallel (a body's inside test casts a ray through its mesh: most of the set-up
// time of a large scene) and appended in plane order, so the particles' order does not depend on the threads.
void addBlock(const Context& ctx, const BlockLattice& block, const Vec3d& velocity, const std::vector<BlockLattice>& earlier,
              const std::vector<Wall>& walls, const RigidCoupling* rigid, double r, double spacing, FluidLattice& out) {
    std::vector<BlockLattice> overlapping;  // the earlier blocks within a spacing of this one (most scenes: none)
    for (const BlockLattice& e : earlier)
        if (((e.box.min.array() - spacing) <= block.box.max.array()).all() &&
            ((e.box.max.array() + spacing) >= block.box.min.array()).all())
            overlapping.push_back(e);
    std::vector<FluidLattice> planes(std::size_t(block.n[0]));
    tbb::parallel_for(0, block.n[0], [&](int i) {
        addPlane(ctx, block, i, velocity, overlapping, walls, rigid, r, spacing, planes[std::size_t(i)]);
    });
    for (const FluidLattice& p : planes) {
        out.x.insert(out.x.end(), p.x.begin(), p.x.end());
        out.v.insert(out.v.end(), p.v.begin(), p.v.end());
        out.outsideTanks += p.outsideTanks;
        out.insideWalls += p.insideWalls;
        out.insideBodies += p.insideBodies;
    }
}

// fluid.blocks[]: each block's lattice, as many particles as fit in the block, in the union of the blocks.
FluidLattice readFluidBlocks(const Context& ctx, const Json& blocks, const FluidSettings& fs,
                             const std::vector<Wall>& walls, const RigidCoupling* rigid) {
    const double r = fs.particleRadius, spacing = fs.spacing();
    FluidLattice out;
    if (blocks.empty()) ctx.fail("fluid.blocks", "the scene has no fluid block; add one with min and max corners");
    std::vector<BlockLattice> earlier;
    for (std::size_t bi = 0; bi < blocks.size(); ++bi) {
        const std::string path = "fluid.blocks[" + std::to_string(bi) + "]";
        BlockLattice block;
        block.box = ctx.box(blocks[bi], path);
        const Vec3d vel = ctx.vec(blocks[bi]["velocity"], path + ".velocity");
        if (bi > 0) out.bounds.extend(block.box); else out.bounds = block.box;
        int* n = block.n;
        for (int a = 0; a < ctx.dimension; ++a) n[a] = int(std::floor((block.box.max[a] - block.box.min[a]) / spacing + 1e-6));
        if (std::size_t(n[0]) * n[1] * n[2] == 0 || n[0] == 0 || n[1] == 0 || n[2] == 0)
            ctx.fail(path, "the block is thinner than one particle diameter (2r = " + std::to_string(spacing) + " m)");
        if (double(n[0]) * n[1] * n[2] > 4.0e9) ctx.fail(path, "the block holds more than 4e9 particles");
        addBlock(ctx, block, vel, earlier, walls, rigid, r, spacing, out);
        earlier.push_back(block);
    }
    if (out.x.empty())
        ctx.fail("fluid.blocks", "every fluid particle lies inside a wall, obstacle or body, or outside the tanks; nothing to "
                                 "simulate (lattice points: " + std::to_string(out.outsideTanks) + " outside the tanks, " +
                                 std::to_string(out.insideWalls) + " inside walls or obstacles, " +
                                 std::to_string(out.insideBodies) + " inside rigid bodies)");
    return out;
}

// simulation.domain: given, or everything the scene contains (`bounds`: the blocks) plus 4r. Returns
// whether the domain is closed (BuiltScene::closedDomain).
bool readDomain(const Context& ctx, const Json& scene, const std::vector<Wall>& walls, Aabb bounds, FluidSettings& fs) {
    const Json& sim = scene["simulation"];
    const Json& blocks = scene["fluid"]["blocks"];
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
        fs.domain = bounds.expanded(4 * fs.particleRadius);
    }
    if (ctx.dimension == 2) fs.domain.min[2] = -fs.supportRadius(), fs.domain.max[2] = fs.supportRadius();
    return closedDomain;
}

// outputs.probes: names unique within the scene (they become CSV columns), sensor faces with a normal.
ProbeSettings readProbes(const Context& ctx, const Json& o) {
    ProbeSettings p;
    p.plot = o["plot"].get<bool>();
    if (const std::string e = o["experiment"].get<std::string>(); !e.empty()) {
        const std::filesystem::path ep(e);
        // Absolute: gnuplot reads it from the output directory.
        p.experimentCsv = std::filesystem::absolute(ep.is_absolute() ? ep : std::filesystem::path(ctx.file).parent_path() / ep)
                              .lexically_normal().string();
        std::error_code ec;
        if (!std::filesystem::is_regular_file(p.experimentCsv, ec))
            ctx.fail("outputs.probes.experiment", "file " + p.experimentCsv + " not found (paths are relative to the scene file)");
    }
    std::set<std::string> names;
    auto named = [&](const Json& e, const std::string& path) {
        const std::string name = e["name"].get<std::string>();
        if (name.empty() || name.find_first_of(",\"' \t") != std::string::npos)
            ctx.fail(path + ".name", "a probe name must be non-empty, without commas, quotes or spaces (it is a CSV column)");
        if (!names.insert(name).second) ctx.fail(path + ".name", "another probe is already called \"" + name + "\"");
        return name;
    };
    if (o.contains("pressure")) {
        p.pressureRateHz = o["pressure"]["rate"].get<double>();
        const Json& points = o["pressure"]["points"];
        for (std::size_t k = 0; k < points.size(); ++k) {
            const std::string path = "outputs.probes.pressure.points[" + std::to_string(k) + "]";
            PressureProbe q{named(points[k], path), ctx.vec(points[k]["position"], path + ".position"),
                            ctx.vec(points[k]["normal"], path + ".normal"), points[k]["size"].get<double>()};
            if (q.size > 0 && q.normal.norm() == 0) ctx.fail(path + ".normal", "a sensor face (size > 0) needs its normal");
            p.pressure.push_back(q);
        }
    }
    if (o.contains("gauges")) {
        p.gaugeRateHz = o["gauges"]["rate"].get<double>();
        const Json& lines = o["gauges"]["lines"];
        for (std::size_t k = 0; k < lines.size(); ++k) {
            const std::string path = "outputs.probes.gauges.lines[" + std::to_string(k) + "]";
            p.gauges.push_back({named(lines[k], path), ctx.vec(lines[k]["position"], path + ".position"),
                                lines[k]["height"].get<double>(), lines[k]["reading"].get<std::string>() == "highest"});
        }
    }
    if (o.contains("forces")) {
        p.forceRateHz = o["forces"]["rate"].get<double>();
        const Json& regions = o["forces"]["regions"];
        if (regions.size() > std::size_t(WallLoads::kMaxRegions))
            ctx.fail("outputs.probes.forces.regions", "at most " + std::to_string(WallLoads::kMaxRegions) + " force probes");
        for (std::size_t k = 0; k < regions.size(); ++k) {
            const std::string path = "outputs.probes.forces.regions[" + std::to_string(k) + "]";
            p.forces.push_back({named(regions[k], path), ctx.box(regions[k], path),
                                ctx.vec(regions[k]["moment_point"], path + ".moment_point")});
        }
    }
    return p;
}

// Force probes and wall pressure sensors read the pressure solves' boundary terms between the solve and the
// position update (the WallLoads effect); a sensor face with no wall sample behind it is an error.
void addProbeLoads(const Context& ctx, const ProbeSettings& probes, Simulation& s) {
    if (std::any_of(probes.pressure.begin(), probes.pressure.end(), [](const PressureProbe& p) { return !p.onWall(); }))
        s.addEffect(std::make_unique<PressureAverage>());
    std::vector<LoadRegion> regions = probeLoadRegions(probes, ctx.dimension, s.settings().particleRadius);
    if (regions.empty()) return;
    if (regions.size() > std::size_t(WallLoads::kMaxRegions))
        ctx.fail("outputs.probes", "at most " + std::to_string(WallLoads::kMaxRegions) + " force probes and wall pressure sensors together");
    const auto& xb = s.boundary().get<Vec3>("x");
    std::size_t region = probes.forces.size();
    for (std::size_t k = 0; k < probes.pressure.size(); ++k) {
        if (!probes.pressure[k].onWall()) continue;
        bool covered = false;
        for (std::size_t b = 0; b < s.boundary().size() && !covered; ++b) covered = regions[region].box.contains(xb[b].cast<double>());
        if (!covered)
            ctx.fail("outputs.probes.pressure.points[" + std::to_string(k) + "]",
                     "size > 0 makes \"" + probes.pressure[k].name + "\" a wall sensor, but no wall or body surface lies under its face; "
                     "put position on a wall's surface with normal pointing into the fluid, or set size 0 for a point in the fluid");
        ++region;
    }
    s.addEffect(std::make_unique<WallLoads>(std::move(regions)));
}

// name, simulation.end_time and .fps, outputs.*: what the runner writes.
BuiltScene readOutputs(const Context& ctx, const Json& scene) {
    const Json& sim = scene["simulation"];
    BuiltScene out;
    out.name = scene["name"].get<std::string>();
    out.endTime = sim["end_time"].get<double>();
    out.fps = sim["fps"].get<double>();
    out.writeParticles = scene["outputs"].contains("particles");
    out.outputs = scene["outputs"];
    out.writeBodies = scene["outputs"].contains("bodies");
    out.writeBodyMeshes = out.writeBodies && scene["outputs"]["bodies"]["meshes"].get<bool>();
    out.checkpointEvery = scene["outputs"]["checkpoint_every"].get<long>();
    out.writeEnergy = scene["outputs"].contains("energy");
    if (out.writeEnergy && scene["outputs"]["energy"].contains("region"))
        out.energy.region = ctx.box(scene["outputs"]["energy"]["region"], "outputs.energy.region");
    if (scene["outputs"].contains("probes")) out.probes = readProbes(ctx, scene["outputs"]["probes"]);
    return out;
}

// The Akinci samples of every tank and obstacle, in the order of boundaries[].
std::vector<SampledWall> addWallSamples(const Context& ctx, const std::vector<Wall>& walls, Simulation& s) {
    const double r = s.settings().particleRadius, spacing = s.settings().spacing();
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
    return sampled;
}

// What an effect's factory may read besides its own block.
struct EffectInputs {
    const Context& ctx;
    const Json& scene;
    const std::vector<Wall>& walls;
    const std::vector<SampledWall>& sampled;
    const Simulation& sim;  // settings, fluid and wall samples in place; no effects yet
};

// effects.NAME: builds the effect from its (resolved) block `e` at JSON path `path`.
using EffectFactory = std::unique_ptr<Effect> (*)(const EffectInputs& in, const Json& e, const std::string& path);

std::unique_ptr<Effect> makeGravity(const EffectInputs& in, const Json& e, const std::string& path) {
    return std::make_unique<Gravity>(in.ctx.vec(e["g"], path + ".g"));
}

std::unique_ptr<Effect> makeXsph(const EffectInputs&, const Json& e, const std::string&) {
    return std::make_unique<Xsph>(e["epsilon"].get<double>());
}

std::unique_ptr<Effect> makeViscosity(const EffectInputs&, const Json& e, const std::string&) {
    return std::make_unique<Viscosity>(e["nu"].get<double>());
}

std::unique_ptr<Effect> makeVorticityConfinement(const EffectInputs&, const Json& e, const std::string&) {
    VorticityConfinementSettings vs;
    vs.epsilon = e["epsilon"].get<double>();
    vs.wallsInCurl = e["walls_in_curl"].get<bool>();
    return std::make_unique<VorticityConfinement>(vs);
}

std::unique_ptr<Effect> makeEmitter(const EffectInputs& in, const Json& e, const std::string& path) {
    const Context& ctx = in.ctx;
    const double r = in.sim.settings().particleRadius;
    EmitterSettings es;
    es.centre = ctx.vec(e["centre"], path + ".centre");
    es.direction = ctx.vec(e["direction"], path + ".direction");
    if (!(es.direction.norm() > 0)) ctx.fail(path + ".direction", "the direction must not be zero");
    const Json& hs = e["half_size"];
    if (hs.size() != 2) ctx.fail(path + ".half_size", "expected 2 half extents [a, b] along the inflow's in-plane axes, got " + hs.dump());
    es.halfExtents = Vec3d(hs[0].get<double>(), hs.size() > 1 ? hs[1].get<double>() : 0.0, 0);
    if (!(es.halfExtents.x() >= r) || (ctx.dimension == 3 && !(es.halfExtents.y() >= r)))
        ctx.fail(path + ".half_size", "the inflow must be at least one particle (2r) wide");
    es.speed = e["speed"].get<double>();
    es.startTime = e["start"].get<double>();
    es.endTime = e["end"].get<double>();
    if (!(es.endTime > es.startTime)) ctx.fail(path + ".end", "must be later than start");
    return std::make_unique<Emitter>(es, in.scene["simulation"]["end_time"].get<double>());
}

std::unique_ptr<Effect> makeSink(const EffectInputs& in, const Json& e, const std::string& path) {
    return std::make_unique<Sink>(in.ctx.box(e, path));
}

std::unique_ptr<Effect> makeNoSlip(const EffectInputs& in, const Json& e, const std::string& path) {
    return makeNoSlipWalls(in.ctx, e, path, in.walls, in.sampled, in.sim.boundary());
}

std::unique_ptr<Effect> makeMicropolar(const EffectInputs& in, const Json& mp, const std::string& path) {
    const Context& ctx = in.ctx;
    MicropolarSettings ms;
    ms.transferCoefficient = mp["transfer"].get<double>();
    ms.microinertia = mp["inertia"].get<double>();
    ms.omegaSmoothing = mp["omega_xsph"].get<double>();
    ms.viscosity = mp["viscosity"].get<double>();
    ms.rotationalViscosity = mp["rotational_viscosity"].get<double>();
    ms.torque = ctx.axial(mp["torque"], path + ".torque");  // turns ω, which is about z in 2D
    ms.mode = mp["mode"].get<std::string>() == "paper" ? MicropolarMode::Paper : MicropolarMode::Bounded;
    ms.curl = mp["curl"].get<std::string>() == "difference" ? MicropolarCurl::Difference : MicropolarCurl::Symmetric;
    ms.wallsInCurl = mp["walls_in_curl"].get<bool>();
    ms.onePass = mp["one_pass"].get<bool>();
    ms.bodySpinExchange = mp["body_spin"].get<bool>();
    ms.restitution = mp["restitution"].get<double>();
    // Second law (paper Section 3.2): μ ≥ 0 and μ_t ≥ −μ.
    if (ms.transferCoefficient < -ms.viscosity)
        ctx.fail(path + ".transfer", "the second law of thermodynamics needs transfer ≥ −viscosity (ν_t ≥ −ν); got ν_t = " +
                                         mp["transfer"].dump() + " m²/s with ν = " + mp["viscosity"].dump() + " m²/s");
    if (ms.viscosity > 0 && in.scene["effects"].contains("viscosity"))
        ctx.fail(path + ".viscosity", "ν is set both here and in effects.viscosity; set it in one place");
    return std::make_unique<Micropolar>(ms);
}

// One factory per effect the registry knows (effects.* in scene_schema.cpp).
const std::map<std::string, EffectFactory>& effectFactories() {
    static const std::map<std::string, EffectFactory> factories = {
        {"gravity", makeGravity},
        {"xsph", makeXsph},
        {"viscosity", makeViscosity},
        {"vorticity_confinement", makeVorticityConfinement},
        {"emitter", makeEmitter},
        {"sink", makeSink},
        {"no_slip_walls", makeNoSlip},
        {"micropolar", makeMicropolar},
    };
    return factories;
}

// Effects, in the order the scene names them: the stages run them in that order, and floating-point
// results depend on it.
void addEffects(const EffectInputs& in, Simulation& s) {
    const Json& effects = in.scene["effects"];
    for (auto it = effects.begin(); it != effects.end(); ++it) {
        const std::string path = "effects." + it.key();
        const auto factory = effectFactories().find(it.key());
        if (factory == effectFactories().end()) in.ctx.fail(path, "no effect of that name is built");  // the registry refuses it first
        s.addEffect(factory->second(in, it.value(), path));
    }
}

}  // namespace

std::vector<LoadRegion> probeLoadRegions(const ProbeSettings& s, int dimension, double particleRadius) {
    std::vector<LoadRegion> regions;
    for (const ForceProbe& f : s.forces) regions.push_back({OrientedBox::of(f.box), f.momentPoint, SampleClock{s.forceRateHz}});
    const double r = particleRadius, offset = akinciWallOffset(r, dimension);
    for (const PressureProbe& p : s.pressure) {
        if (!p.onWall()) continue;
        const Vec3d n = p.normal.normalized();
        OrientedBox face;
        face.axis[0] = n;
        if (dimension == 2) {
            face.axis[1] = Vec3d(-n.y(), n.x(), 0);
            face.axis[2] = Vec3d::UnitZ();
        } else {
            const Vec3d helper = std::abs(n.x()) < 0.9 ? Vec3d::UnitX() : Vec3d::UnitY();
            face.axis[1] = n.cross(helper).normalized();
            face.axis[2] = n.cross(face.axis[1]);
        }
        face.centre = p.position - 0.5 * offset * n;
        face.half = Vec3d(0.5 * offset + r, 0.5 * p.size, dimension == 2 ? r : 0.5 * p.size);
        regions.push_back({face, p.position, SampleClock{s.pressureRateHz}});
    }
    return regions;
}

BuiltScene buildScene(const Json& scene, const std::string& file, Distribution* distribution) {
    const Context ctx{file, scene["simulation"]["dimension"].get<int>()};
    FluidSettings fs = readSimulationSettings(ctx, scene);
    const std::vector<Wall> walls = readBoundaries(ctx, scene);
    std::unique_ptr<RigidCoupling> rigid = readBodies(ctx, scene, fs, walls);  // before the fluid: see readBodies
    const FluidLattice fluid = readFluidBlocks(ctx, scene["fluid"]["blocks"], fs, walls, rigid.get());
    const bool closedDomain = readDomain(ctx, scene, walls, fluid.bounds, fs);

    BuiltScene out = readOutputs(ctx, scene);
    out.removedOutsideTanks = fluid.outsideTanks;
    out.removedInsideWalls = fluid.insideWalls;
    out.removedInsideBodies = fluid.insideBodies;
    out.closedDomain = closedDomain;
    for (const Wall& w : walls)
        if (w.inside) {
            Aabb tank = w.box;
            if (w.openTop) tank.max[1] = 1e300;
            if (ctx.dimension == 2) tank.min[2] = -1e300, tank.max[2] = 1e300;  // a 2D scene's slab has no z walls
            out.tanks.push_back(tank);
        }
    out.simulation = std::make_unique<Simulation>(fs);
    Simulation& s = *out.simulation;
    s.addFluidParticles(fluid.x, fluid.v);
    const std::vector<SampledWall> sampled = addWallSamples(ctx, walls, s);
    if (rigid) rigid->addBoundaryParticles(s);
    addEffects({ctx, scene, walls, sampled, s}, s);
    // Rigid coupling runs after the other effects in each stage it joins (it reads what they recorded).
    if (rigid) {
        out.rigid = rigid.get();
        s.addEffect(std::move(rigid));
    }
    addProbeLoads(ctx, out.probes, s);
    if (distribution) s.setDistribution(distribution);
    s.initialize();
    // On several processes each holds its own particles by now: the largest scale, so that all limit alike.
    const double share = scene["simulation"]["pressure"]["correction_speed_share"].get<double>();
    s.setCompressionCorrectionSpeed(share * s.maxOverProcesses(sceneSpeedScale(s, out.rigid)));
    return out;
}

}  // namespace swirl
