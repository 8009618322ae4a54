// What a scene's outputs.vdb and outputs.preview blocks ask for, read from the resolved JSON: plain settings with
// units, no OpenVDB. The run's front (frame_outputs.h) validates them before it loads the render plugin, and the
// plugin (app/render) renders by them.
#pragma once

#include "app/scene/scene_schema.h"
#include "fluid/types.h"

#include <string>
#include <vector>

namespace swirl {

// Level-set surface of the particles: the union of spheres of radius radiusScale · r (large enough to close the
// gaps of the lattice of spacing 2r: radiusScale ≥ √3), eroded so that a flat face of the resting lattice lies on
// average r beyond the outermost centres, where a fluid block's face is (by 0.82 r for the default scale 2; the
// union's bumps would otherwise sit 0.18 r inside the face and lose 5–10 % of a small block's volume), then
// smoothed by mean-curvature flow. A lone droplet keeps a sphere of radius ≈ 1.18 r.
// Defaults equal the registry's (outputs.vdb.*; scene_schema.cpp), so a preview without outputs.vdb builds the
// same surface.
// method "zhu_bridson" instead builds φ from the SPH field (app/render/zhu_bridson_surface.h) with smoothing
// radius R, "yu_turk" from an anisotropic colour field (app/render/yu_turk_surface.h); radiusScale and
// smoothingIterations then do not apply.
struct SurfaceSettings {
    // "zhu_bridson" (app/render/zhu_bridson_surface.h), "yu_turk" (app/render/yu_turk_surface.h) or "spheres" (the
    // union above)
    std::string method = "zhu_bridson";
    double smoothingRadius = 0;      // R, m; 0: 4r (two lattice spacings)
    double anisotropyRatio = 4;      // yu_turk: k_r, the kernels' longest over shortest axis at most
    double centreSmoothing = 0.9;    // yu_turk: λ, the particle centres' smoothing towards their neighbours' mean
    double voxelSize = 0;        // m; 0: the particle radius r
    double radiusScale = 2.0;    // sphere radius over r before the erosion
    int smoothingIterations = 1; // mean-curvature flow steps after the erosion
    double halfWidth = 3.0;      // narrow-band half width, voxels
    bool clipToTanks = true;     // zhu_bridson: the surface stays inside the tanks (outputs.vdb.clip_to_tanks)
    std::vector<Aabb> tanks;     // m: the scene's tanks (boxes with inside: true; an open top reaches up), set by the app
    double voxelSizeFor(double r) const { return voxelSize > 0 ? voxelSize : r; }
    double smoothingRadiusFor(double r) const { return smoothingRadius > 0 ? smoothingRadius : 4 * r; }
};

struct VdbSettings {
    bool enabled = false;
    SurfaceSettings surface;
    bool velocity = false, omega = false, density = false;
    double fieldVoxelSize = 0;  // m; 0: the particle spacing 2r
    bool points = false;
    bool halfFloat = false;     // the float grids written as 16-bit floats (the points keep their own encoding)
    std::string compression = "auto";  // the values' codec: "auto", "blosc" or "none" (writeVdb)
    std::string mesh = "none";  // "none", "ply" or "obj"
    double meshAdaptivity = 0;  // volumeToMesh adaptivity in [0, 1]; 0 keeps every quad
    double fieldVoxelSizeFor(double r) const { return fieldVoxelSize > 0 ? fieldVoxelSize : 2 * r; }
};
// Reads the resolved `outputs.vdb` block (absent: enabled = false, defaults).
VdbSettings vdbSettingsFrom(const Json& outputs);

struct PreviewCamera {
    Vec3d position{0, 0, 3};  // m
    Vec3d lookAt{0, 0, 0};    // m
    Vec3d up{0, 1, 0};
    double fovDegrees = 45;   // vertical field of view
};

struct PreviewSettings {
    bool enabled = false;
    int width = 640, height = 360;  // px
    PreviewCamera camera;
    bool frames = true;        // preview.NNNN.png per frame
    bool contactSheet = true;  // preview_sheet.png at the end
    int sheetColumns = 4;
    int sheetFrames = 12;
    bool backdrop = true;      // floor and far walls of the boundary's bounding box
};
// Reads the resolved `outputs.preview` block (absent: enabled = false).
PreviewSettings previewSettingsFrom(const Json& outputs);

}  // namespace swirl
