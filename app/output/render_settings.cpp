#include "app/output/render_settings.h"

namespace swirl {

VdbSettings vdbSettingsFrom(const Json& outputs) {
    VdbSettings s;
    if (!outputs.contains("vdb")) return s;
    const Json& o = outputs["vdb"];
    s.enabled = true;
    s.surface.method = o["surface_method"].get<std::string>();
    s.surface.smoothingRadius = o["smoothing_radius"].get<double>();
    s.surface.anisotropyRatio = o["anisotropy_ratio"].get<double>();
    s.surface.centreSmoothing = o["centre_smoothing"].get<double>();
    s.surface.voxelSize = o["voxel_size"].get<double>();
    s.surface.radiusScale = o["radius_scale"].get<double>();
    s.surface.smoothingIterations = o["smoothing_iterations"].get<int>();
    s.surface.halfWidth = o["half_width"].get<double>();
    s.surface.clipToTanks = o["clip_to_tanks"].get<bool>();
    s.velocity = o["velocity"].get<bool>();
    s.omega = o["omega"].get<bool>();
    s.density = o["density"].get<bool>();
    s.fieldVoxelSize = o["field_voxel_size"].get<double>();
    s.points = o["points"].get<bool>();
    s.halfFloat = o["half_float"].get<bool>();
    s.compression = o["compression"].get<std::string>();
    s.mesh = o["mesh"].get<std::string>();
    s.meshAdaptivity = o["mesh_adaptivity"].get<double>();
    return s;
}

namespace {

Vec3d vec3(const Json& v) { return Vec3d(v[0].get<double>(), v[1].get<double>(), v.size() > 2 ? v[2].get<double>() : 0.0); }

}  // namespace

PreviewSettings previewSettingsFrom(const Json& outputs) {
    PreviewSettings s;
    if (!outputs.contains("preview")) return s;
    const Json& o = outputs["preview"];
    s.enabled = true;
    s.width = o["width"].get<int>();
    s.height = o["height"].get<int>();
    s.frames = o["frames"].get<bool>();
    s.contactSheet = o["contact_sheet"].get<bool>();
    s.sheetColumns = o["sheet_columns"].get<int>();
    s.sheetFrames = o["sheet_frames"].get<int>();
    s.backdrop = o["backdrop"].get<bool>();
    const Json& c = o["camera"];
    s.camera.position = vec3(c["position"]);
    s.camera.lookAt = vec3(c["look_at"]);
    s.camera.up = vec3(c["up"]);
    s.camera.fovDegrees = c["fov"].get<double>();
    return s;
}

}  // namespace swirl
