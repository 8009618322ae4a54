#include "app/analysis/cavity_sampling.h"

#include "app/analysis/cavity_field.h"
#include "app/analysis/sampling.h"
#include "app/exit_codes.h"
#include "app/output/file_util.h"
#include "app/output/ply_writer.h"
#include "app/output/image.h"
#include "app/scene/scene.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>

namespace swirl {


namespace {

// The cavity is the scene's first boundary box, square, in the x–y plane.
struct CavityGeometry {
    Vec3d origin;  // m: lower-left corner
    double size;   // m: edge
};

CavityGeometry readCavityGeometry(const Json& scene, const std::string& file) {
    if (scene["boundaries"].empty()) throw SceneError(file + ": boundaries: sample needs the cavity's box");
    const Json& box = scene["boundaries"][0];
    const Vec3d lo(box["min"][0].get<double>(), box["min"][1].get<double>(), 0);
    const double size = box["max"][0].get<double>() - lo[0];
    if (std::abs(box["max"][1].get<double>() - lo[1] - size) > 1e-9 * size)
        throw SceneError(file + ": boundaries[0]: sample expects a square cavity");
    return {lo, size};
}

// u on the vertical and v on the horizontal centre line at 129 points (Ghia's finest grid), over the lid speed.
void writeCentrelines(const ParticleData& data, const CubicSplineKernel& kernel, const CavityGeometry& c,
                      const CavitySampleOptions& o) {
    ReferenceProfile uLine, vLine;
    for (int k = 0; k <= 128; ++k) {
        uLine.position.push_back(k / 128.0);
        vLine.position.push_back(k / 128.0);
    }
    uLine.value.assign(129, 0.0);
    vLine.value.assign(129, 0.0);
    const ProfileError u = compareCentreline(data, kernel, uLine, true, c.origin, c.size, o.lidSpeed);
    const ProfileError v = compareCentreline(data, kernel, vLine, false, c.origin, c.size, o.lidSpeed);
    std::string uCsv = "y,u\n", vCsv = "x,v\n";
    for (int k = 0; k <= 128; ++k) {
        uCsv += std::to_string(uLine.position[k]) + "," + std::to_string(u.sampled[k]) + "\n";
        vCsv += std::to_string(vLine.position[k]) + "," + std::to_string(v.sampled[k]) + "\n";
    }
    writeFileAtomically(o.outDir + "/centreline_u.csv", uCsv);
    writeFileAtomically(o.outDir + "/centreline_v.csv", vCsv);
    std::cout << "wrote " << o.outDir << "/centreline_u.csv and centreline_v.csv (unit cavity coordinates, "
              << "velocities over the lid speed)\n";
}

// The whole field: grid CSV, picture, vortex centres.
void writeField(const ParticleData& data, const CubicSplineKernel& kernel, const CavityGeometry& c,
                const CavitySampleOptions& o) {
    const CavityField field = sampleCavityField(data, kernel, c.origin, c.size, o.lidSpeed, o.grid);
    std::string fieldCsv = "x,y,u,v,psi\n";
    for (int j = 0; j < field.n; ++j)
        for (int i = 0; i < field.n; ++i) {
            const Vec3d& u = field.velocity[std::size_t(j) * field.n + i];
            char line[160];
            std::snprintf(line, sizeof line, "%.6f,%.6f,%.6g,%.6g,%.6g\n", (i + 0.5) / field.n, (j + 0.5) / field.n,
                          u.x(), u.y(), field.at(field.streamFunction, i, j));
            fieldCsv += line;
        }
    writeFileAtomically(o.outDir + "/field.csv", fieldCsv);
    writeFileAtomically(o.outDir + "/velocity.png", encodePng(renderCavityField(field, 512)));
    Json vortices = Json::array();
    for (const VortexCentre& v : findVortexCentres(field, 0.08, o.vortexThreshold))
        vortices.push_back({{"where", v.where}, {"x", v.x}, {"y", v.y}, {"psi", v.psi},
                            {"sense", v.sense < 0 ? "clockwise" : "counter-clockwise"}});
    Json vj = {{"units", "unit cavity; psi over lid speed times L"}, {"grid", o.grid}, {"vortices", vortices}};
    writeFileAtomically(o.outDir + "/vortices.json", vj.dump(2) + "\n");
    std::printf("%zu vortex centres", vortices.size());
    if (!vortices.empty())
        std::printf("; primary at (%.4f, %.4f), psi %.4f", vortices[0]["x"].get<double>(), vortices[0]["y"].get<double>(),
                    vortices[0]["psi"].get<double>());
    std::printf(" (field.csv, velocity.png, vortices.json)\n");
}

// One error against its limit (negative: none).
struct LimitCheck {
    const char* what;    // the error, as printed
    const char* option;  // the option that set the limit
    double error, limit;
    bool exceeded() const { return limit >= 0 && !(error <= limit); }  // a NaN error fails too
};

// Centre-line errors against Ghia, Ghia & Shin (1982), Tables I and II, at Reynolds number o.reynolds; returns
// false when one exceeds its limit (each named on stderr).
bool writeGhiaErrors(const ParticleData& data, const CubicSplineKernel& kernel, const CavityGeometry& c,
                     const CavitySampleOptions& o) {
    const ReferenceProfile gu = readGhiaProfile(o.referenceDir + "/ghia1982_table1_u_vertical_centerline.csv", o.reynolds);
    const ReferenceProfile gv = readGhiaProfile(o.referenceDir + "/ghia1982_table2_v_horizontal_centerline.csv", o.reynolds);
    const ProfileError eu = compareCentreline(data, kernel, gu, true, c.origin, c.size, o.lidSpeed);
    const ProfileError ev = compareCentreline(data, kernel, gv, false, c.origin, c.size, o.lidSpeed);
    const LimitCheck checks[] = {{"u(x = 0.5) L2", "--max-u-l2", eu.l2, o.maxUL2},
                                 {"u(x = 0.5) max", "--max-u-error", eu.max, o.maxUMax},
                                 {"v(y = 0.5) L2", "--max-v-l2", ev.l2, o.maxVL2},
                                 {"v(y = 0.5) max", "--max-v-error", ev.max, o.maxVMax}};
    Json limits = Json::object();
    Json exceeded = Json::array();
    for (const LimitCheck& c : checks) {
        if (c.limit >= 0) limits[c.option + 2] = c.limit;
        if (c.exceeded()) exceeded.push_back(c.option + 2);
    }
    Json errors = {{"reynolds", o.reynolds},
                   {"source", "Ghia, Ghia & Shin, J. Comput. Phys. 48 (1982) 387, Tables I and II"},
                   {"u_vertical_centreline", {{"l2", eu.l2}, {"max", eu.max}}},
                   {"v_horizontal_centreline", {{"l2", ev.l2}, {"max", ev.max}}}};
    if (o.anyLimit()) {
        errors["limits"] = limits;
        errors["exceeded"] = exceeded;
    }
    writeFileAtomically(o.outDir + "/ghia_errors.json", errors.dump(2) + "\n");
    std::printf("Ghia Re = %d: u(x = 0.5) L2 %.4f max %.4f; v(y = 0.5) L2 %.4f max %.4f\n", o.reynolds, eu.l2, eu.max,
                ev.l2, ev.max);
    std::fflush(stdout);
    for (const LimitCheck& c : checks)
        if (c.exceeded())
            std::fprintf(stderr, "swirl sample: validation failed: %s error %.4f exceeds %s %.4f\n", c.what, c.error,
                         c.option, c.limit);
    if (o.anyLimit() && exceeded.empty())
        std::printf("Ghia Re = %d: every error within its limit\n", o.reynolds);
    return exceeded.empty();
}

}  // namespace

int sampleCavity(const CavitySampleOptions& o) {
    try {
        if (o.anyLimit() && o.reynolds <= 0)
            throw std::invalid_argument("--max-u-l2, --max-u-error, --max-v-l2 and --max-v-error need --reynolds");
        const Json scene = loadScene(o.scene, o.overrides);
        const CavityGeometry cavity = readCavityGeometry(scene, o.scene);
        const double r = scene["simulation"]["particle_radius"].get<double>();
        const CubicSplineKernel kernel(Real(4 * r), scene["simulation"]["dimension"].get<int>());
        const ParticleData data = readParticlesPly(o.frame);
        ensureWritableDirectory(o.outDir);
        writeCentrelines(data, kernel, cavity, o);
        writeField(data, kernel, cavity, o);
        if (o.reynolds > 0 && !writeGhiaErrors(data, kernel, cavity, o)) return kExitValidationFailed;
        return kExitSuccess;
    } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return kExitBadInput;
    }
}

}  // namespace swirl
