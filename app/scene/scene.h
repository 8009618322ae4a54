// Scene files: JSON in SI units, validated against the parameter registry (scene_schema.h), and turned
// into a ready-to-step Simulation (scene_builder.cpp).
#pragma once

#include "app/scene/scene_schema.h"
#include "fluid/effects/wall_loads.h"
#include "fluid/simulation.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace swirl {

class RigidCoupling;

// outputs.energy (app/output/energy_writer.h).
struct EnergyOutputSettings {
    std::optional<Aabb> region;  // m: the box of region_kinetic_J and region_mean_curl_per_s
};

// outputs.probes (app/output/probes.h).
struct PressureProbe {
    std::string name;
    Vec3d position{0, 0, 0};  // m: a point in the fluid, or (size > 0) the centre of a sensor face on a wall
    Vec3d normal{0, 0, 0};    // the face's normal, out of the wall into the fluid (any length; needed when size > 0)
    double size = 0;          // m: edge of the sensor face (0: a point in the fluid)
    bool onWall() const { return size > 0; }
};
struct WaveGauge {
    std::string name;
    Vec3d foot{0, 0, 0};  // m: the lowest point of the gauge's vertical line
    double height = 0;    // m: its length upwards
    // "contiguous": the water standing on the foot, read upwards to the first dry point (a wire gauge on the
    // floor; spray and jets above an air gap are not water there); "highest": the highest wet point on the line.
    bool highest = false;
};
struct ForceProbe {
    std::string name;
    Aabb box;                     // m: the boundary samples inside
    Vec3d momentPoint{0, 0, 0};   // m
};
struct ProbeSettings {
    std::vector<PressureProbe> pressure;
    double pressureRateHz = 0;
    std::vector<WaveGauge> gauges;
    double gaugeRateHz = 0;
    std::vector<ForceProbe> forces;
    double forceRateHz = 0;
    std::string experimentCsv;  // overlaid on the plots ("" for none)
    bool plot = true;
    bool any() const { return !pressure.empty() || !gauges.empty() || !forces.empty(); }
};

// The boundary regions whose loads the probes read (the WallLoads effect's, in this order): every force probe's
// box, then the slab of wall samples behind each wall pressure sensor (PressureProbe::onWall): the face, `size`
// along each tangent, from r in front of the wall's surface to the sample layer `akinciWallOffset` + r behind it.
std::vector<LoadRegion> probeLoadRegions(const ProbeSettings& s, int dimension, double particleRadius);

// Reads and parses a scene file; a missing file or malformed JSON throws SceneError naming the file
// (and line/column for syntax errors).
Json readSceneFile(const std::string& path);
// The same for scene text already in memory; `file` names it in messages.
Json parseSceneText(const std::string& text, const std::string& file);

// Applies "--set path=value" overrides to the raw scene before validation. `path` uses dots and [i]
// ("simulation.end_time", "fluid.blocks[0].max"); `value` is JSON, or a plain string if it is not.
void applyOverride(Json& scene, const std::string& assignment, const std::string& file);

// readSceneFile + overrides + resolveScene.
Json loadScene(const std::string& path, const std::vector<std::string>& overrides = {});

struct BuiltScene {
    std::string name;
    std::unique_ptr<Simulation> simulation;
    double endTime = 0;  // s
    double fps = 30;     // 1/s
    bool writeParticles = false;
    Json outputs;  // the resolved `outputs` block: the VDB and preview exporters read their settings here
    // Lattice points of fluid.blocks left out at the start (a point two overlapping blocks share is one point).
    std::size_t removedOutsideTanks = 0;    // outside a tank's box: the block reaches beyond the tank
    std::size_t removedInsideWalls = 0;     // in a tank's wall layer (within r/2 of its faces) or in an obstacle
    std::size_t removedInsideBodies = 0;    // inside rigid bodies
    RigidCoupling* rigid = nullptr;         // owned by the simulation; null without rigid bodies
    bool writeBodies = false;               // bodies.csv and bodies.0001.json
    bool writeBodyMeshes = false;           // <name>.0001.obj
    bool writeEnergy = false;               // energy.csv (outputs.energy)
    EnergyOutputSettings energy;
    ProbeSettings probes;                   // outputs.probes (none: nothing sampled)
    long checkpointEvery = 0;               // steps between checkpoints (outputs.checkpoint_every; 0: none)
    // The fluid has no way out: it starts inside closed tanks, or the scene gives simulation.domain. Fluid
    // outside the domain is then a leak, which stops the run (fluid/step_guard.h); otherwise it is outflow.
    bool closedDomain = false;
    std::vector<Aabb> tanks;  // m: the boxes of boundaries[] with inside: true (an open top reaches up)
};

// Builds the simulation a resolved scene describes. Inconsistent scenes (a vector with z != 0 in a 2D
// scene, a block with min > max, no fluid, time_step.min > max) throw SceneError naming the JSON path.
// Overlapping fluid blocks fill their union (readFluidBlocks in scene_builder.cpp).
// With a distribution (fluid/distribution.h) the simulation shares its fluid with other processes; it is set
// before initialize().
BuiltScene buildScene(const Json& resolved, const std::string& file, Distribution* distribution = nullptr);

}  // namespace swirl
