// VDB export benchmark: time per frame and file size, per million particles, for the surface alone and for the
// surface with every grid and the points (the mesh separately). Prints a Markdown table for docs/performance.md.
//   bench_vdb_export [--particles N] [--frame particles.NNNN.ply --radius R] [--repeats K] [--threads T]
//                    [--method spheres|zhu_bridson|yu_turk] [--surface-only] [--shape] [--half-float]
//                    [--compression auto|blosc|none] [--stages]
// --stages also prints, per input, the surface-only export's stages (cell index, band mask, φ, redistancing, …,
// encoding and writing: writeVdbFrame's StageTimer), each the median over the repeats. --shape prints the surface's area and volume (OpenVDB's LevelSetMeasure) instead of timings: on a frame of
// flowing water, a grainier surface has more area. --half-float writes the float grids as 16-bit floats
// (outputs.vdb.half_float); --compression picks the values' codec (outputs.vdb.compression).
// Default input: a resting cube of N = 1,000,000 particles (100³, r = 5 mm) with a shear flow, and the same
// particles with every layer above half height thrown up as spray (random jitter of 20 r), the hard case for
// the narrow band.
#include "app/output/ply_writer.h"
#include "app/analysis/sampling.h"
#include "app/output/frame_memory.h"
#include "app/render/vdb_export.h"

#include <openvdb/tools/LevelSetMeasure.h>
#include <openvdb/tools/ParticlesToLevelSet.h>

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

using namespace swirl;
namespace fs = std::filesystem;

namespace {

struct Input {
    std::string name;
    ParticleData data;
    std::vector<Vec3> omega;
    double radius;
    ParticleView view() const {
        ParticleView p;
        p.size = data.x.size();
        p.position = data.x.data();
        p.velocity = data.v.data();
        p.omega = omega.data();
        p.density = data.density.data();
        p.radius = radius;
        p.restDensity = 1000;
        p.mass = 1000 * std::pow(2 * radius, 3);
        return p;
    }
};

Input cube(std::size_t n, bool spray) {
    Input in;
    in.radius = 0.005;
    in.name = spray ? "cube, upper half as spray" : "resting cube";
    const int side = int(std::round(std::cbrt(double(n))));
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> jitter(-20, 20);
    for (int i = 0; i < side; ++i)
        for (int j = 0; j < side; ++j)
            for (int k = 0; k < side; ++k) {
                Vec3d x = in.radius * Vec3d(1 + 2 * i, 1 + 2 * j, 1 + 2 * k);
                if (spray && j > side / 2) x += in.radius * Vec3d(jitter(rng), jitter(rng), jitter(rng));
                in.data.x.push_back(x.cast<Real>());
                in.data.v.push_back(Vec3(Real(x[1]), 0, Real(0.1)));
                in.data.density.push_back(Real(1000));
                in.omega.push_back(Vec3(0, 0, Real(-1)));
            }
    return in;
}

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Result {
    double ms;
    double bytes;
};

// Median of `repeats` full frame exports (build, encode, atomic write) into `dir`; bytes of the frame's files.
// With `stages`, each export's stage times are appended to it.
Result measure(const Input& in, const VdbSettings& s, int repeats, const fs::path& dir,
               std::vector<StageTimer>* stages = nullptr) {
    std::vector<double> t;
    double bytes = 0;
    for (int r = 0; r < repeats; ++r) {
        fs::remove_all(dir);
        fs::create_directories(dir);
        StageTimer timer;
        const double t0 = now();
        writeVdbFrame(in.view(), s, FrameInfo{1, 0.0, "bench", in.radius}, dir.string(), stages ? &timer : nullptr);
        t.push_back(1000 * (now() - t0));
        if (stages) stages->push_back(timer);
        bytes = 0;
        for (auto& e : fs::directory_iterator(dir)) bytes += double(fs::file_size(e.path()));
    }
    std::sort(t.begin(), t.end());
    return {t[t.size() / 2], bytes};
}

// The median over the exports of each stage's ms, in the stages' order.
void printStages(const std::string& input, const std::vector<StageTimer>& exports) {
    std::printf("\n| %s: stage | ms per frame (median of %zu) |\n|---|---|\n", input.c_str(), exports.size());
    for (const StageTimer::Stage& stage : exports.front().stages()) {
        std::vector<double> ms;
        for (const StageTimer& e : exports)
            for (const StageTimer::Stage& s : e.stages())
                if (s.name == stage.name) ms.push_back(1000 * s.seconds);
        std::sort(ms.begin(), ms.end());
        std::printf("| %s | %.1f |\n", stage.name.c_str(), ms[ms.size() / 2]);
    }
}

// Where the surface's time goes (the default settings): OpenVDB's sphere rasterisation alone, then the whole
// buildSurface (rasterisation, band trim, renormalisation, erosion, smoothing).
void surfaceBreakdown(const Input& in) {
    struct Centres {
        using PosType [[maybe_unused]] = openvdb::Vec3R;  // ParticlesToLevelSet reads it
        const Input* in;
        std::size_t size() const { return in->data.x.size(); }
        void getPos(std::size_t i, openvdb::Vec3R& p) const {
            const Vec3& x = in->data.x[i];
            p = openvdb::Vec3R(x[0], x[1], x[2]);
        }
    };
    const SurfaceSettings s;
    const double r = in.radius;
    double t0 = now();
    auto grid = openvdb::createLevelSet<openvdb::FloatGrid>(s.voxelSizeFor(r), s.halfWidth);
    openvdb::tools::ParticlesToLevelSet<openvdb::FloatGrid> raster(*grid);
    raster.setRmin(0);
    raster.rasterizeSpheres(Centres{&in}, s.radiusScale * r);
    raster.finalize(true);
    const double tRaster = now() - t0;
    t0 = now();
    const auto g = buildSurface(in.view(), s);
    std::printf("surface of %s: buildSurface %.0f ms, of which ParticlesToLevelSet about %.0f ms; %zu active voxels\n",
                in.name.c_str(), 1000 * (now() - t0), 1000 * tRaster,
                std::size_t(g->activeVoxelCount()));
}

}  // namespace

int main(int argc, char** argv) {
    if (!std::getenv("SWIRL_BENCH_DEFAULT_MALLOC")) reuseLargeAllocationsAcrossFrames();  // as the swirl binary does
    std::size_t n = 1000000;
    int repeats = 3, threads = 0;
    std::string framePath, method = "spheres", compression = "auto";
    bool surfaceOnlyRows = false, shapeOnly = false, halfFloat = false, stageRows = false;
    double frameRadius = 0;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--particles") && i + 1 < argc) n = std::size_t(std::atof(argv[++i]));
        else if (!std::strcmp(argv[i], "--frame") && i + 1 < argc) framePath = argv[++i];
        else if (!std::strcmp(argv[i], "--radius") && i + 1 < argc) frameRadius = std::atof(argv[++i]);
        else if (!std::strcmp(argv[i], "--repeats") && i + 1 < argc) repeats = std::max(1, std::atoi(argv[++i]));
        else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--method") && i + 1 < argc) method = argv[++i];
        else if (!std::strcmp(argv[i], "--surface-only")) surfaceOnlyRows = true;
        else if (!std::strcmp(argv[i], "--shape")) shapeOnly = true;
        else if (!std::strcmp(argv[i], "--half-float")) halfFloat = true;
        else if (!std::strcmp(argv[i], "--compression") && i + 1 < argc) compression = argv[++i];
        else if (!std::strcmp(argv[i], "--stages")) stageRows = true;
        else {
            std::fprintf(stderr, "usage: %s [--particles N] [--frame FILE.ply --radius R] [--repeats K] [--threads T] [--method spheres|zhu_bridson|yu_turk] [--surface-only] [--shape] [--half-float] [--compression auto|blosc|none] [--stages]\n", argv[0]);
            return 2;
        }
    }
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    std::vector<Input> inputs;
    if (!framePath.empty()) {
        if (frameRadius <= 0) {
            std::fprintf(stderr, "--frame needs --radius (the scene's particle radius, m)\n");
            return 2;
        }
        Input in;
        in.name = fs::path(framePath).filename().string();
        in.data = readParticlesPly(framePath);
        in.omega.assign(in.data.x.size(), Vec3::Zero());
        in.radius = frameRadius;
        inputs.push_back(std::move(in));
    } else {
        inputs.push_back(cube(n, false));
        inputs.push_back(cube(n, true));
    }

    VdbSettings surfaceOnly;
    surfaceOnly.enabled = true;
    surfaceOnly.surface.method = method;
    surfaceOnly.halfFloat = halfFloat;
    surfaceOnly.compression = compression;
    VdbSettings full = surfaceOnly;
    full.velocity = full.omega = full.density = full.points = true;
    VdbSettings mesh = surfaceOnly;
    mesh.mesh = "ply";
    if (shapeOnly) {
        std::printf("| input | method | area m² | volume m³ | particles' volume m³ |\n|---|---|---|---|---|\n");
        for (const Input& in : inputs) {
            const ParticleView p = in.view();
            const auto g = buildSurface(p, surfaceOnly.surface);
            openvdb::tools::LevelSetMeasure<openvdb::FloatGrid> m(*g);
            double particles = 0;
            for (std::size_t i = 0; i < p.size; ++i) particles += p.mass / double(p.density[i]);
            std::printf("| %s | %s | %.5f | %.6f | %.6f |\n", in.name.c_str(), method.c_str(), m.area(), m.volume(),
                        particles);
        }
        return 0;
    }
    const fs::path dir = fs::temp_directory_path() / ("swirl_bench_vdb_" + std::to_string(::getpid()));
    std::printf("%d threads, median of %d exports per row (build + encode + atomic write to %s)\n\n",
                threads > 0 ? threads : tbb::info::default_concurrency(), repeats, fs::temp_directory_path().c_str());
    std::printf("| input | particles | export | ms per frame | MB per frame | ms per M particles | MB per M particles |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    if (method == "spheres")
        for (const Input& in : inputs) surfaceBreakdown(in);
    std::printf("\n");
    std::vector<std::pair<std::string, std::vector<StageTimer>>> stageTables;
    for (const Input& in : inputs) {
        const double millions = in.data.x.size() / 1e6;
        const std::pair<const char*, const VdbSettings*> rows[] = {
            {"surface", &surfaceOnly}, {"surface + vel, omega, density + points", &full}, {"surface + PLY mesh", &mesh}};
        for (auto& [label, s] : rows) {
            if (surfaceOnlyRows && s != &surfaceOnly) continue;
            std::vector<StageTimer>* stages = nullptr;
            if (stageRows && s == &surfaceOnly) stages = &stageTables.emplace_back(in.name, std::vector<StageTimer>{}).second;
            const Result r = measure(in, *s, repeats, dir, stages);
            std::printf("| %s | %zu | %s (%s) | %.0f | %.2f | %.0f | %.2f |\n", in.name.c_str(), in.data.x.size(), label, method.c_str(), r.ms,
                        r.bytes / 1e6, r.ms / millions, r.bytes / 1e6 / millions);
            std::fflush(stdout);
        }
    }
    for (const auto& [input, exports] : stageTables) printStages(input, exports);
    fs::remove_all(dir);
    return 0;
}
