// Preview pictures: a shaded render of the fluid surface (and any triangle meshes, e.g. rigid bodies) from a
// pinhole camera (PNG encoding and contact sheets: app/output/image.h). People look at these before sending frames to a farm.
#pragma once

#include "app/scene/scene_schema.h"
#include "app/output/image.h"
#include "app/output/render_settings.h"
#include "app/output/preview_mesh.h"

#include <openvdb/openvdb.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace swirl {

class TriangleTree;  // one mesh's triangles in Bullet's BVH (preview.cpp)

// The meshes' trees, kept from one preview to the next: a mesh whose triangles have not changed (a static body,
// the backdrop) is not built again (the three dragons of dragons.json took 0.3 s per frame to build).
class PreviewMeshTrees {
public:
    PreviewMeshTrees();
    ~PreviewMeshTrees();
    // One tree per mesh, in order: the last call's where its triangles are the same, built otherwise; trees of
    // meshes no longer drawn are dropped.
    std::vector<const TriangleTree*> treesFor(const std::vector<PreviewMesh>& meshes);

private:
    std::vector<std::unique_ptr<TriangleTree>> trees_;
};

// Ray-casts the level set (OpenVDB's LevelSetRayIntersector; null or empty: no fluid) and the meshes (each in a
// bounding-volume tree; `trees`, if given, keeps them for the next call), shading the nearest hit with a key
// light, a fill light and a rim highlight; rows run in parallel. The output depends only on the inputs.
Image renderPreview(const openvdb::FloatGrid* surface, const std::vector<PreviewMesh>& meshes,
                    const PreviewCamera& camera, int width, int height, PreviewMeshTrees* trees = nullptr);

}  // namespace swirl
