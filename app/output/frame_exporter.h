// The exporters of outputs.vdb (OpenVDB surfaces, grids, points, meshes) and outputs.preview (shaded PNGs),
// behind an interface. Their implementation (app/render) needs OpenVDB, and merely loading libopenvdb costs a
// process ~27 MB of memory, its symbol and relocation tables (docs/performance.md). So it is built as a plugin,
// libswirl_render.so, that FrameOutputs (frame_outputs.h) loads only for a scene that names one of the two
// blocks: a scene that asks for neither never maps OpenVDB.
//
// The contract between the two sides: the host has read and validated the settings (render_settings.h) before
// it calls the plugin; the plugin keeps the timer pointer for the
// exporter's life; exceptions (std::runtime_error naming a file) cross back to the host's catch. Host and
// plugin must come from the same build: swirl_render_plugin_abi() names it, and the host refuses any other.
#pragma once

#include "app/output/image.h"
#include "app/output/particle_view.h"
#include "app/output/preview_mesh.h"
#include "app/output/render_settings.h"
#include "fluid/stage_timer.h"

#include <optional>
#include <string>
#include <vector>

namespace swirl {

class FrameExporter {
public:
    virtual ~FrameExporter() = default;
    // Writes frame `frame` (1-based, at time t in s) into `dir`; `bodies` are drawn into the preview.
    virtual void writeFrame(const ParticleView& particles, double time, const std::string& dir, int frame,
                            const std::vector<PreviewMesh>& bodies) = 0;
    // Writes the contact sheet (preview_sheet.png) when asked for.
    virtual void finish(const std::string& dir) = 0;
    // The contact sheet's tiles so far, one per previewed frame (checkpoints keep them).
    virtual std::vector<Image>& thumbnails() = 0;
};

// What the plugin is told about the scene.
struct FrameExporterRequest {
    VdbSettings vdb;                 // outputs.vdb, its surface's tanks set (they clip it: clip_to_tanks)
    PreviewSettings preview;         // outputs.preview
    std::string scene;               // the scene's name, written into each VDB file's metadata
    std::optional<Aabb> backdropBox;  // m: the boundary particles' bounding box, where the preview draws a backdrop
    StageTimer* timer = nullptr;     // "export vdb" and "export preview" are timed here
};

// The plugin's entry points (extern "C", found with dlsym by these names).
using CreateFrameExporter = FrameExporter* (*)(const FrameExporterRequest& request);
using RenderPluginAbi = const char* (*)();
inline constexpr const char* kCreateFrameExporterSymbol = "swirl_create_frame_exporter";
inline constexpr const char* kRenderPluginAbiSymbol = "swirl_render_plugin_abi";

// One string for "the same build": swirl's version (SWIRL_PLUGIN_VERSION, set by CMake on both libraries), the
// compiler and the field precision. Compiled into both sides from this header, so a host and a plugin built
// apart disagree on it.
#ifndef SWIRL_PLUGIN_VERSION
#error "SWIRL_PLUGIN_VERSION must be defined (CMakeLists.txt sets it on swirl_output and swirl_render)"
#endif
inline const char* renderPluginAbi() {
    return "swirl " SWIRL_PLUGIN_VERSION " / " __VERSION__
#ifdef SWIRL_DOUBLE
           " / double";
#else
           " / float";
#endif
}

}  // namespace swirl
