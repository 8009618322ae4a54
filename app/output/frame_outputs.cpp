#include "app/output/frame_outputs.h"

#include "coupling/rigid_coupling.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#ifndef SWIRL_RENDER_PLUGIN_BUILD_PATH
#define SWIRL_RENDER_PLUGIN_BUILD_PATH ""
#endif

namespace swirl {

std::vector<PreviewMesh> bodyPreviewMeshes(const RigidCoupling& rigid) {
    std::vector<PreviewMesh> meshes;
    for (std::size_t k = 0; k < rigid.states().size(); ++k) {
        const TriangleMesh m = rigid.worldMesh(k);
        PreviewMesh pm;
        pm.colour = Vec3d(0.85, 0.45, 0.2);
        for (const auto& t : m.triangles) pm.triangles.push_back({m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]});
        meshes.push_back(std::move(pm));
    }
    return meshes;
}

std::vector<std::string> renderPluginCandidates() {
    if (const char* env = std::getenv("SWIRL_RENDER_PLUGIN"); env && *env) return {env};
    namespace fs = std::filesystem;
    const std::string name = "libswirl_render.so";
    std::vector<std::string> out;
    const auto besideAndAbove = [&](const fs::path& file) {
        std::error_code ec;
        const fs::path here = fs::weakly_canonical(file, ec).parent_path();
        if (ec || here.empty()) return;
        for (const fs::path& dir : {here, here.parent_path()})
            if (std::find(out.begin(), out.end(), (dir / name).string()) == out.end()) out.push_back((dir / name).string());
    };
    // The running program (symbolic links resolved: a swirl linked into a bin/ folder finds its build's plugin) and
    // the object that holds this code (the Python module, for one).
    std::error_code ec;
    if (const fs::path exe = fs::read_symlink("/proc/self/exe", ec); !ec) besideAndAbove(exe);
    Dl_info self{};
    if (dladdr(reinterpret_cast<void*>(&renderPluginCandidates), &self) && self.dli_fname && *self.dli_fname)
        besideAndAbove(fs::path(self.dli_fname));
    if (*SWIRL_RENDER_PLUGIN_BUILD_PATH) out.push_back(SWIRL_RENDER_PLUGIN_BUILD_PATH);
    return out;
}

namespace {

// The plugin's factory, loaded once per process and never unloaded (its exporters and OpenVDB's registries live
// as long as the process).
struct LoadedPlugin {
    std::mutex mutex;
    CreateFrameExporter create = nullptr;
    std::string path;
};
LoadedPlugin& loadedPlugin() {
    static LoadedPlugin plugin;
    return plugin;
}

CreateFrameExporter loadRenderPlugin() {
    LoadedPlugin& loaded = loadedPlugin();
    const std::lock_guard<std::mutex> lock(loaded.mutex);
    if (loaded.create) return loaded.create;
    std::string tried;
    for (const std::string& path : renderPluginCandidates()) {
        if (!std::filesystem::exists(path)) {
            tried += "\n  " + path + ": no such file";
            continue;
        }
        void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            tried += "\n  " + path + ": " + dlerror();
            continue;
        }
        auto abi = reinterpret_cast<RenderPluginAbi>(dlsym(handle, kRenderPluginAbiSymbol));
        auto factory = reinterpret_cast<CreateFrameExporter>(dlsym(handle, kCreateFrameExporterSymbol));
        if (!abi || !factory) {
            tried += "\n  " + path + ": not a swirl render plugin";
            dlclose(handle);
            continue;
        }
        if (std::string(abi()) != renderPluginAbi()) {
            tried += "\n  " + path + ": built for " + abi() + ", not for this swirl (" + renderPluginAbi() + ")";
            dlclose(handle);
            continue;
        }
        loaded.path = path;
        return loaded.create = factory;
    }
    throw std::runtime_error("outputs.vdb and outputs.preview need the render plugin libswirl_render.so, and none "
                             "could be loaded (set SWIRL_RENDER_PLUGIN to its path, or build the target "
                             "swirl_render):" + tried);
}

}  // namespace

FrameOutputs::FrameOutputs(const Json& outputs, Simulation& sim, const std::string& sceneName, const std::string& file,
                           const std::vector<Aabb>& tanks) {
    FrameExporterRequest request;
    request.vdb = vdbSettingsFrom(outputs);
    request.preview = previewSettingsFrom(outputs);
    if (!request.vdb.enabled && !request.preview.enabled) return;
    if (request.vdb.omega && !sim.fluid().has("micropolar.omega"))
        throw SceneError(file + ": outputs.vdb.omega: the fluid has no angular velocity; add effects.micropolar "
                                "or set omega to false");
    const PreviewCamera& camera = request.preview.camera;
    if (request.preview.enabled && (camera.lookAt - camera.position).norm() == 0)
        throw SceneError(file + ": outputs.preview.camera.look_at: must differ from the camera position");
    const auto& xb = sim.boundary().get<Vec3>("x");
    if (request.preview.enabled && request.preview.backdrop && xb.size() > 0) {
        Aabb box{Vec3d::Constant(1e300), Vec3d::Constant(-1e300)};
        for (std::size_t i = 0; i < xb.size(); ++i) box.extend(Aabb{xb[i].cast<double>(), xb[i].cast<double>()});
        request.backdropBox = box;
    }
    request.vdb.surface.tanks = tanks;
    request.scene = sceneName;
    request.timer = &sim.timer();
    exporter_.reset(loadRenderPlugin()(request));
}

FrameOutputs::~FrameOutputs() = default;

std::string loadedRenderPlugin() {
    LoadedPlugin& loaded = loadedPlugin();
    const std::lock_guard<std::mutex> lock(loaded.mutex);
    return loaded.path;
}

bool FrameOutputs::any() const { return exporter_ != nullptr; }

std::vector<Image>& FrameOutputs::thumbnails() { return exporter_ ? exporter_->thumbnails() : noThumbnails_; }

void FrameOutputs::writeFrame(const Simulation& sim, const std::string& dir, int frame,
                              const std::vector<PreviewMesh>& bodies) {
    if (exporter_) exporter_->writeFrame(viewOf(sim), sim.time(), dir, frame, bodies);
}

void FrameOutputs::writeFrame(const ParticleView& view, double time, const std::string& dir, int frame,
                              const std::vector<PreviewMesh>& bodies) {
    if (exporter_) exporter_->writeFrame(view, time, dir, frame, bodies);
}

void FrameOutputs::finish(const std::string& dir) {
    if (exporter_) exporter_->finish(dir);
}

}  // namespace swirl
