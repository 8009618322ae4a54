#include "app/frame_outputs.h"

#include "app/file_util.h"
#include "app/preview.h"
#include "app/vdb_export.h"

#include <filesystem>

namespace swirl {

struct FrameOutputs::Impl {
    VdbSettings vdb;
    PreviewSettings preview;
    std::string scene;
    StageTimer::Id vdbStage = 0, previewStage = 0;
    StageTimer* timer = nullptr;
    // Contact-sheet tiles: every frame at thumbnail size (a few tens of kB each); the sheet picks evenly spaced ones.
    std::vector<Image> thumbnails;
};

FrameOutputs::FrameOutputs(const Json& outputs, Simulation& sim, const std::string& sceneName, const std::string& file)
    : impl_(std::make_unique<Impl>()) {
    impl_->vdb = vdbSettingsFrom(outputs);
    impl_->preview = previewSettingsFrom(outputs);
    impl_->scene = sceneName;
    impl_->timer = &sim.timer();
    if (impl_->vdb.enabled) {
        impl_->vdbStage = sim.timer().add("export vdb");
        if (impl_->vdb.omega && !sim.fluid().has("micropolar.omega"))
            throw SceneError(file + ": outputs.vdb.omega: the fluid has no angular velocity; add effects.micropolar "
                                    "or set omega to false");
    }
    if (impl_->preview.enabled) {
        impl_->previewStage = sim.timer().add("export preview");
        if ((impl_->preview.camera.lookAt - impl_->preview.camera.position).norm() == 0)
            throw SceneError(file + ": outputs.preview.camera.look_at: must differ from the camera position");
    }
}

FrameOutputs::~FrameOutputs() = default;

bool FrameOutputs::any() const { return impl_->vdb.enabled || impl_->preview.enabled; }

void FrameOutputs::writeFrame(const Simulation& sim, const std::string& dir, int frame,
                              const std::vector<TriangleMesh>& bodies) {
    Impl& m = *impl_;
    if (!any()) return;
    const ParticleView view = viewOf(sim);
    openvdb::FloatGrid::Ptr surface;
    if (m.vdb.enabled)
        m.timer->time(m.vdbStage, [&] {
            surface = writeVdbFrame(view, m.vdb, FrameInfo{frame, sim.time(), m.scene, view.radius}, dir);
        });
    if (m.preview.enabled)
        m.timer->time(m.previewStage, [&] {
            if (!surface) surface = buildSurface(view, m.vdb.surface);  // the registry's defaults without outputs.vdb
            const Image img = renderPreview(surface.get(), bodies, m.preview.camera, m.preview.width, m.preview.height);
            if (m.preview.frames)
                writeFileAtomically((std::filesystem::path(dir) / frameFileName("preview", frame, "png")).string(),
                                    encodePng(img));
            if (m.preview.contactSheet) m.thumbnails.push_back(downscale(img, std::max(64, m.preview.width / 4)));
        });
}

void FrameOutputs::finish(const std::string& dir) {
    Impl& m = *impl_;
    if (!m.preview.enabled || !m.preview.contactSheet || m.thumbnails.empty()) return;
    m.timer->time(m.previewStage, [&] {
        // Evenly spaced frames, first and last included.
        const std::size_t n = m.thumbnails.size(), k = std::min<std::size_t>(n, std::size_t(m.preview.sheetFrames));
        std::vector<Image> picked;
        for (std::size_t i = 0; i < k; ++i) picked.push_back(m.thumbnails[k > 1 ? i * (n - 1) / (k - 1) : 0]);
        writeFileAtomically((std::filesystem::path(dir) / "preview_sheet.png").string(),
                            encodePng(contactSheet(picked, m.preview.sheetColumns)));
    });
}

}  // namespace swirl
