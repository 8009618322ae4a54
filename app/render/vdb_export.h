// OpenVDB exports of the fluid for offline rendering (Houdini, Blender, ...): a narrow-band level set
// `surface`, optional `vel` / `omega` / `density` grids, an optional PointDataGrid of the particles and an
// optional surface mesh. Everything is in world space, metres; only the app layer sees OpenVDB.
#pragma once

#include "app/output/particle_view.h"
#include "app/scene/scene_schema.h"
#include "fluid/simulation.h"

#include <openvdb/openvdb.h>
#include <openvdb/points/PointDataGrid.h>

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
    std::string mesh = "none";  // "none", "ply" or "obj"
    double meshAdaptivity = 0;  // volumeToMesh adaptivity in [0, 1]; 0 keeps every quad
    double fieldVoxelSizeFor(double r) const { return fieldVoxelSize > 0 ? fieldVoxelSize : 2 * r; }
};
// Reads the resolved `outputs.vdb` block (absent: enabled = false, defaults).
VdbSettings vdbSettingsFrom(const Json& outputs);

// Narrow-band SDF, grid class level set, named "surface"; φ < 0 inside, background = halfWidth voxels.
openvdb::FloatGrid::Ptr buildSurface(const ParticleView& p, const SurfaceSettings& s);

// Particle quantities rasterised onto a grid of voxel size `voxelSize` with trilinear (tent) weights w_i(x):
//   vel(x)     = Σ w_i v_i / Σ w_i             ("vel", Vec3, contravariant-relative)
//   omega(x)   = Σ w_i ω_i / Σ w_i             ("omega", same; only with micropolar)
//   density(x) = Σ m_i w_i / (ρ0 voxelSize³)   ("density", fog volume: 1 where a voxel holds fluid at rest density)
// Active voxels are those some particle reaches; the gather runs per leaf in parallel and is reproducible.
struct FieldGrids {
    openvdb::Vec3SGrid::Ptr velocity, omega;
    openvdb::FloatGrid::Ptr density;
};
FieldGrids buildFieldGrids(const ParticleView& p, double voxelSize, bool velocity, bool omega, bool density);

// PointDataGrid "points" with P (16-bit fixed point within voxels of 4r, i.e. about eight particles per voxel),
// v, omega (when present), density and pscale (= r, Houdini's sphere radius).
openvdb::points::PointDataGrid::Ptr buildPointsGrid(const ParticleView& p);

// Surface mesh of the level set's zero crossing, outward-facing counter-clockwise polygons.
struct SurfaceMesh {
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    std::vector<openvdb::Vec4I> quads;
};
SurfaceMesh meshSurface(const openvdb::FloatGrid& surface, double adaptivity);
std::string encodeMeshPly(const SurfaceMesh& m);  // binary little-endian: float x y z, uchar/int vertex_indices
std::string encodeMeshObj(const SurfaceMesh& m);

// File metadata: frame, time (s), scene name, particle radius (m).
struct FrameInfo {
    int frame = 1;
    double time = 0;
    std::string scene;
    double particleRadius = 0;
};

// The .vdb file's bytes for these grids, with the frame's metadata on the file.
std::string encodeVdb(const openvdb::GridPtrVec& grids, const FrameInfo& info);


// Builds and atomically writes this frame's files into `dir`; returns the surface (the preview reuses it).
// A failed write throws std::runtime_error naming the file; no partial file is left.
openvdb::FloatGrid::Ptr writeVdbFrame(const ParticleView& p, const VdbSettings& s, const FrameInfo& info,
                                      const std::string& dir);

}  // namespace swirl
