#include "app/output/frame_outputs.h"

#include "app/output/file_util.h"
#include "app/output/preview.h"
#include "app/output/vdb_export.h"
#include "coupling/rigid_coupling.h"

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
    std::vector<PreviewMesh> backdrop;  // far walls and floor of the boundary's bounding box
    PreviewMeshTrees meshTrees;         // the bodies' and backdrop's trees, rebuilt only for meshes that moved
};

std::vector<Image>& FrameOutputs::thumbnails() { return impl_->thumbnails; }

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

}  // namespace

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

FrameOutputs::FrameOutputs(const Json& outputs, Simulation& sim, const std::string& sceneName, const std::string& file,
                           const std::vector<Aabb>& tanks)
    : impl_(std::make_unique<Impl>()) {
    impl_->vdb = vdbSettingsFrom(outputs);
    impl_->vdb.surface.tanks = tanks;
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
        const auto& xb = sim.boundary().get<Vec3>("x");
        if (impl_->preview.backdrop && xb.size() > 0) {
            Aabb box{Vec3d::Constant(1e300), Vec3d::Constant(-1e300)};
            for (std::size_t i = 0; i < xb.size(); ++i) box.extend(Aabb{xb[i].cast<double>(), xb[i].cast<double>()});
            impl_->backdrop = cutawayBox(box, impl_->preview.camera.position);
        }
    }
}

FrameOutputs::~FrameOutputs() = default;

bool FrameOutputs::any() const { return impl_->vdb.enabled || impl_->preview.enabled; }

void FrameOutputs::writeFrame(const Simulation& sim, const std::string& dir, int frame,
                              const std::vector<PreviewMesh>& bodies) {
    if (any()) writeFrame(viewOf(sim), sim.time(), dir, frame, bodies);
}

void FrameOutputs::writeFrame(const ParticleView& view, double time, const std::string& dir, int frame,
                              const std::vector<PreviewMesh>& bodies) {
    Impl& m = *impl_;
    if (!any()) return;
    openvdb::FloatGrid::Ptr surface;
    if (m.vdb.enabled)
        m.timer->time(m.vdbStage, [&] {
            surface = writeVdbFrame(view, m.vdb, FrameInfo{frame, time, m.scene, view.radius}, dir);
        });
    if (m.preview.enabled)
        m.timer->time(m.previewStage, [&] {
            if (!surface) surface = buildSurface(view, m.vdb.surface);  // the registry's defaults without outputs.vdb
            std::vector<PreviewMesh> meshes = m.backdrop;
            meshes.insert(meshes.end(), bodies.begin(), bodies.end());
            const Image img = renderPreview(surface.get(), meshes, m.preview.camera, m.preview.width, m.preview.height, &m.meshTrees);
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
