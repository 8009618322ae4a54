// The render plugin's entry points (libswirl_render.so, app/output/frame_exporter.h): the VDB files and the
// preview pictures of each frame, as the scene's outputs.vdb and outputs.preview blocks ask.
#include "app/output/file_util.h"
#include "app/output/frame_exporter.h"
#include "app/render/preview.h"
#include "app/render/vdb_export.h"

#include <filesystem>

namespace swirl {
namespace {

// The faces of `box` seen from inside, from the camera: the floor and far walls of a cut-away tank, so the fluid is
// seen in context without the near walls hiding it. Faces whose plane the camera is behind are left out.
std::vector<PreviewMesh> cutawayBox(const Aabb& box, const Vec3d& eye) {
    PreviewMesh floor, walls;
    floor.colour = Vec3d(0.30, 0.30, 0.31);
    walls.colour = Vec3d(0.14, 0.145, 0.16);
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            const double plane = side ? box.max[axis] : box.min[axis];
            const bool cameraInside = side ? eye[axis] < plane : eye[axis] > plane;
            if (!cameraInside) continue;
            if (axis == 1 && side == 1) continue;  // no lid
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            if (box.max[u] <= box.min[u] || box.max[v] <= box.min[v]) continue;
            auto corner = [&](int cu, int cv) {
                Vec3d c;
                c[axis] = plane;
                c[u] = cu ? box.max[u] : box.min[u];
                c[v] = cv ? box.max[v] : box.min[v];
                return c;
            };
            PreviewMesh& m = axis == 1 ? floor : walls;
            m.triangles.push_back({corner(0, 0), corner(1, 0), corner(1, 1)});
            m.triangles.push_back({corner(0, 0), corner(1, 1), corner(0, 1)});
        }
    return {floor, walls};
}

class RenderExporter final : public FrameExporter {
public:
    explicit RenderExporter(const FrameExporterRequest& r) : vdb_(r.vdb), preview_(r.preview), scene_(r.scene), timer_(r.timer) {
        if (vdb_.enabled) vdbStage_ = timer_->add("export vdb");
        if (preview_.enabled) {
            previewStage_ = timer_->add("export preview");
            if (r.backdropBox) backdrop_ = cutawayBox(*r.backdropBox, preview_.camera.position);
        }
    }

    void writeFrame(const ParticleView& view, double time, const std::string& dir, int frame,
                    const std::vector<PreviewMesh>& bodies) override {
        openvdb::FloatGrid::Ptr surface;
        if (vdb_.enabled)
            timer_->time(vdbStage_, [&] {
                surface = writeVdbFrame(view, vdb_, FrameInfo{frame, time, scene_, view.radius}, dir);
            });
        if (preview_.enabled)
            timer_->time(previewStage_, [&] {
                if (!surface) surface = buildSurface(view, vdb_.surface);  // the registry's defaults without outputs.vdb
                std::vector<PreviewMesh> meshes = backdrop_;
                meshes.insert(meshes.end(), bodies.begin(), bodies.end());
                const Image img = renderPreview(surface.get(), meshes, preview_.camera, preview_.width, preview_.height, &meshTrees_);
                if (preview_.frames)
                    writeFileAtomically((std::filesystem::path(dir) / frameFileName("preview", frame, "png")).string(),
                                        encodePng(img));
                if (preview_.contactSheet) thumbnails_.push_back(downscale(img, std::max(64, preview_.width / 4)));
            });
    }

    void finish(const std::string& dir) override {
        if (!preview_.enabled || !preview_.contactSheet || thumbnails_.empty()) return;
        timer_->time(previewStage_, [&] {
            // Evenly spaced frames, first and last included.
            const std::size_t n = thumbnails_.size(), k = std::min<std::size_t>(n, std::size_t(preview_.sheetFrames));
            std::vector<Image> picked;
            for (std::size_t i = 0; i < k; ++i) picked.push_back(thumbnails_[k > 1 ? i * (n - 1) / (k - 1) : 0]);
            writeFileAtomically((std::filesystem::path(dir) / "preview_sheet.png").string(),
                                encodePng(contactSheet(picked, preview_.sheetColumns)));
        });
    }

    std::vector<Image>& thumbnails() override { return thumbnails_; }

private:
    VdbSettings vdb_;
    PreviewSettings preview_;
    std::string scene_;
    StageTimer* timer_;
    StageTimer::Id vdbStage_ = 0, previewStage_ = 0;
    // Contact-sheet tiles: every frame at thumbnail size (a few tens of kB each); the sheet picks evenly spaced ones.
    std::vector<Image> thumbnails_;
    std::vector<PreviewMesh> backdrop_;  // far walls and floor of the boundary's bounding box
    PreviewMeshTrees meshTrees_;         // the bodies' and backdrop's trees, rebuilt only for meshes that moved
};

}  // namespace
}  // namespace swirl

// The only symbols the plugin exports (CMakeLists.txt links it with -fvisibility=hidden and --exclude-libs).
extern "C" __attribute__((visibility("default"))) swirl::FrameExporter*
swirl_create_frame_exporter(const swirl::FrameExporterRequest& request) {
    return new swirl::RenderExporter(request);
}

extern "C" __attribute__((visibility("default"))) const char* swirl_render_plugin_abi() {
    return swirl::renderPluginAbi();
}
