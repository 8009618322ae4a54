// The per-frame exporters a scene's `outputs` block asks for, beyond the particle PLY files: OpenVDB files
// (outputs.vdb) and preview pictures (outputs.preview). The runner calls writeFrame once per frame and finish
// at the end; each exporter costs nothing unless its block is named: they live in the render plugin
// (libswirl_render.so, app/output/frame_exporter.h), loaded only when one of the two blocks is. Export time goes
// to its own stages of the simulation's timer ("export vdb", "export preview"), so the summary reports it apart
// from the physics.
#pragma once

#include "app/output/frame_exporter.h"
#include "app/scene/scene_schema.h"
#include "fluid/simulation.h"

#include <memory>
#include <string>
#include <vector>

namespace swirl {

class RigidCoupling;
// The bodies' surfaces as the preview draws them: world space, now, one colour.
std::vector<PreviewMesh> bodyPreviewMeshes(const RigidCoupling& rigid);

class FrameOutputs {
public:
    // Reads the resolved `outputs` block; an impossible request (omega without micropolar) throws SceneError
    // naming the JSON path. `tanks` (m, BuiltScene::tanks) clip the surface (outputs.vdb.clip_to_tanks). With
    // outputs.vdb or outputs.preview, loads the render plugin (renderPluginPath()); one that cannot be found or
    // loaded, or comes from another build, throws std::runtime_error saying where it looked.
    FrameOutputs(const Json& outputs, Simulation& sim, const std::string& sceneName, const std::string& file,
                 const std::vector<Aabb>& tanks = {});
    ~FrameOutputs();

    bool any() const;
    // Writes frame `frame` (1-based) into `dir`; `bodies` are drawn into the preview (rigid bodies, world space).
    // A failed write throws std::runtime_error naming the file, leaving no partial file.
    void writeFrame(const Simulation& sim, const std::string& dir, int frame, const std::vector<PreviewMesh>& bodies = {});
    // The same from particles gathered elsewhere (a run on several MPI ranks gathers them on rank 0), at time t (s).
    void writeFrame(const ParticleView& particles, double time, const std::string& dir, int frame,
                    const std::vector<PreviewMesh>& bodies = {});
    // Writes the contact sheet (preview_sheet.png) when asked for.
    void finish(const std::string& dir);
    // The contact sheet's tiles so far (one per previewed frame), for checkpoints: a resumed run's sheet then
    // shows the frames before the interruption too.
    std::vector<Image>& thumbnails();

private:
    std::unique_ptr<FrameExporter> exporter_;  // null when the scene asks for neither block
    std::vector<Image> noThumbnails_;
};

// Where the render plugin is looked for, in order: $SWIRL_RENDER_PLUGIN alone when it is set (a file); else
// libswirl_render.so next to the running program (its symbolic links resolved) and in that folder's parent
// (tests/ sits one below the build directory), the same beside the binary or module that holds this code, then
// where this build wrote it.
std::vector<std::string> renderPluginCandidates();
// The plugin this process loaded ("" while none is).
std::string loadedRenderPlugin();

}  // namespace swirl
