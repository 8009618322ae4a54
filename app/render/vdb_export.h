// OpenVDB exports of the fluid for offline rendering (Houdini, Blender, ...): a narrow-band level set
// `surface`, optional `vel` / `omega` / `density` grids, an optional PointDataGrid of the particles and an
// optional surface mesh. Everything is in world space, metres; only the app layer sees OpenVDB.
#pragma once

#include "app/output/particle_view.h"
#include "app/output/render_settings.h"
#include "app/scene/scene_schema.h"
#include "fluid/simulation.h"
#include "fluid/stage_timer.h"

#include <openvdb/openvdb.h>
#include <openvdb/points/PointDataGrid.h>

#include <iosfwd>
#include <string>
#include <vector>

namespace swirl {

// Narrow-band SDF, grid class level set, named "surface"; φ < 0 inside, background = halfWidth voxels. With
// `stages`, the wall time of each of the field methods' stages is added to it (the spheres' as one, "surface").
openvdb::FloatGrid::Ptr buildSurface(const ParticleView& p, const SurfaceSettings& s, StageTimer* stages = nullptr);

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

// Writes the .vdb file of these grids to `os`, with the frame's metadata on the file. `compression` (the file's
// codec for the voxel values, on top of OpenVDB's active-mask encoding): "blosc" (LZ4, OpenVDB's default), "none",
// or "auto": Blosc where a sample of the float and vec3 grids' leaves (every 16th) shows it saving at least a tenth
// of their bytes, and always for a file with a points grid.
void writeVdb(std::ostream& os, const openvdb::GridPtrVec& grids, const FrameInfo& info, const std::string& compression = "auto");
// The same file's bytes.
std::string encodeVdb(const openvdb::GridPtrVec& grids, const FrameInfo& info, const std::string& compression = "auto");


// Builds and atomically writes this frame's files into `dir`; returns the surface (the preview reuses it).
// A failed write throws std::runtime_error naming the file; no partial file is left. With `stages`, the wall time
// of each stage is added to it (buildSurface's, then "field grids", "points", "encoding and writing", "mesh").
openvdb::FloatGrid::Ptr writeVdbFrame(const ParticleView& p, const VdbSettings& s, const FrameInfo& info,
                                      const std::string& dir, StageTimer* stages = nullptr);

}  // namespace swirl
