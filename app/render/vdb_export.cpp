#include "app/render/vdb_export.h"

#include "app/output/file_util.h"
#include "app/render/parallel_encoded_grid.h"
#include "app/render/yu_turk_surface.h"
#include "app/render/zhu_bridson_surface.h"

#include <openvdb/io/Stream.h>
#include <openvdb/util/logging.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/LevelSetFilter.h>
#include <openvdb/tools/LevelSetTracker.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/ParticlesToLevelSet.h>
#include <openvdb/tools/PointIndexGrid.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace swirl {

namespace {

void initOpenVdb() {
    static std::once_flag once;
    std::call_once(once, [] {
        openvdb::logging::initialize();  // OpenVDB's warnings go to stderr instead of log4cplus complaining
        openvdb::initialize();
    });
}

openvdb::Vec3d toVdb(const Vec3& v) { return openvdb::Vec3d(double(v[0]), double(v[1]), double(v[2])); }
openvdb::Vec3s toVdbS(const Vec3& v) { return openvdb::Vec3s(float(v[0]), float(v[1]), float(v[2])); }

// ParticlesToLevelSet's particle list: positions only (every sphere has the same radius).
struct SphereCentres {
    using PosType = openvdb::Vec3R;
    const ParticleView* p;
    std::size_t size() const { return p->size; }
    void getPos(std::size_t i, openvdb::Vec3R& xyz) const { xyz = toVdb(p->position[i]); }
};

// Mean height, over r, of the union of spheres of radius scale · r above the outer layer of the resting lattice
// (spacing 2r): the average of sqrt(scale² − d²) over a lattice cell, d the in-plane distance to the nearest
// centre, by midpoint quadrature. Eroding by (this − 1) · r puts a flat face, on average, r beyond the outer
// centres, where a fluid block's face is.
double meanLatticeFaceHeight(double scale) {
    const int n = 64;
    double sum = 0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            const double x = -1 + (i + 0.5) * 2 / n, y = -1 + (j + 0.5) * 2 / n;
            sum += std::sqrt(std::max(0.0, scale * scale - x * x - y * y));
        }
    return sum / (n * n);
}

// Deactivates every voxel more than `voxels` steps from a sign change. The union of spheres puts a dense block's
// whole interior in the band (min_i |x − c_i| − R never drops below −R, less than the band's half width), which
// would make the files and every later pass scale with the volume instead of the surface.
void keepBandAroundInterface(openvdb::FloatGrid& grid, int voxels) {
    auto mask = openvdb::tools::extractIsosurfaceMask(grid.tree(), 0.f);
    openvdb::tools::dilateActiveValues(*mask, voxels, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
    const float bg = grid.background();
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid.tree());
    tbb::parallel_for(leaves.leafRange(), [&](const openvdb::tree::LeafManager<openvdb::FloatTree>::LeafRange& range) {
        for (auto leaf = range.begin(); leaf; ++leaf) {
            const auto* keep = mask->probeConstLeaf(leaf->origin());
            for (openvdb::Index i = 0; i < openvdb::FloatTree::LeafNodeType::SIZE; ++i)
                if (leaf->isValueOn(i) && !(keep && keep->isValueOn(i))) leaf->setValueOff(i, leaf->getValue(i) < 0 ? -bg : bg);
        }
    });
    openvdb::tools::pruneLevelSet(grid.tree());
}

}  // namespace

openvdb::FloatGrid::Ptr buildSurface(const ParticleView& p, const SurfaceSettings& s, StageTimer* stages) {
    initOpenVdb();
    const double dx = s.voxelSizeFor(p.radius);
    const std::vector<Aabb> tanks = s.clipToTanks ? s.tanks : std::vector<Aabb>{};
    if (s.method == "zhu_bridson")
        return buildZhuBridsonSurface(p, dx, s.halfWidth, s.smoothingRadiusFor(p.radius), tanks, stages);
    if (s.method == "yu_turk")
        return buildYuTurkSurface(p, dx, s.halfWidth, {s.smoothingRadiusFor(p.radius), s.anisotropyRatio, s.centreSmoothing},
                                  tanks, stages);
    StageLaps laps(stages);
    const double sphereRadius = s.radiusScale * p.radius;
    const double erosion = std::max(0.0, (meanLatticeFaceHeight(s.radiusScale) - 1) * p.radius);
    const float band = float(s.halfWidth * dx);
    auto grid = openvdb::createLevelSet<openvdb::FloatGrid>(dx, s.halfWidth);
    if (p.size > 0) {
        openvdb::tools::ParticlesToLevelSet<openvdb::FloatGrid> raster(*grid);
        // Spheres below 1.5 voxels are dropped by default: keep every particle (a coarse voxel size is the
        // user's choice; the sphere still marks the droplet).
        raster.setRmin(0.0);
        raster.rasterizeSpheres(SphereCentres{&p}, sphereRadius);
        raster.finalize(true);
        keepBandAroundInterface(*grid, int(std::ceil(s.halfWidth)));
        // The rasterised φ is min_i(|x − c_i| − R): a distance outside the union, but inside it |φ| underestimates
        // the distance to the surface (most in the lattice's gaps), so φ + d alone would reopen the gaps.
        // Renormalising (|∇φ| = 1 from the zero crossing, three first-order sweeps reach beyond the 0.82-voxel
        // erosion) makes it a distance; then the erosion is φ + d. Measured on a dam-break frame (34k particles,
        // docs/performance.md): LevelSetFilter::offset with its default WENO5 scheme made the surface 3× as slow,
        // levelSetRebuild (mesh, then exact distances) 3–5×, WENO5 sweeps here 2.5× the renormalisation time; the
        // resting block's volume moved by 1–3 % between them.
        if (erosion > 0) {
            openvdb::tools::LevelSetTracker<openvdb::FloatGrid> tracker(*grid);
            tracker.setSpatialScheme(openvdb::math::FIRST_BIAS);
            tracker.setNormCount(3);
            tracker.normalize();
            const float d = float(erosion);
            openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
            tbb::parallel_for(leaves.leafRange(), [&](const openvdb::tree::LeafManager<openvdb::FloatTree>::LeafRange& range) {
                for (auto leaf = range.begin(); leaf; ++leaf)
                    for (openvdb::Index i = 0; i < openvdb::FloatTree::LeafNodeType::SIZE; ++i) {
                        if (!leaf->isValueOn(i)) continue;
                        const float phi = leaf->getValue(i) + d;
                        if (phi >= band) leaf->setValueOff(i, band);  // beyond the requested band now
                        else if (phi <= -band) leaf->setValueOff(i, -band);
                        else leaf->setValueOnly(i, phi);
                    }
            });
            openvdb::tools::changeLevelSetBackground(grid->tree(), band);
        }
        if (s.smoothingIterations > 0) {
            openvdb::tools::LevelSetFilter<openvdb::FloatGrid> filter(*grid);
            filter.setSpatialScheme(openvdb::math::FIRST_BIAS);  // one sweep of first-order renormalisation per
            filter.setNormCount(1);                              // pass: the surface is a render proxy
            for (int k = 0; k < s.smoothingIterations; ++k) filter.meanCurvature();
        }
        openvdb::tools::pruneLevelSet(grid->tree());
    }
    grid->setName("surface");
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    laps.lap("surface");
    return grid;
}

namespace {

// The particles binned by the 8³ leaf that holds each one's lower corner voxel, in index space (voxel centres at
// integer coordinates). Sorted by leaf, then by particle index: the summation order per voxel is fixed, so the
// output is reproducible.
struct LeafBins {
    struct Entry {
        openvdb::Coord leaf;  // origin of the leaf holding the particle's lower corner voxel
        std::uint32_t index;
    };
    std::vector<openvdb::Vec3d> ip;        // index-space position per particle
    std::vector<Entry> entries;            // sorted
    std::vector<openvdb::Coord> leaves;    // distinct leaves, sorted
    std::vector<std::size_t> begin;        // leaves[k]'s entries are [begin[k], begin[k + 1])

    LeafBins(const ParticleView& p, double dx) : ip(p.size), entries(p.size) {
        using openvdb::Coord;
        const std::size_t n = p.size;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                ip[i] = toVdb(p.position[i]) / dx;
                const Coord base(int(std::floor(ip[i][0])), int(std::floor(ip[i][1])), int(std::floor(ip[i][2])));
                entries[i] = {base & ~7, std::uint32_t(i)};
            }
        });
        tbb::parallel_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
            return a.leaf < b.leaf || (a.leaf == b.leaf && a.index < b.index);
        });
        for (std::size_t k = 0; k < n; ++k)
            if (k == 0 || entries[k].leaf != entries[k - 1].leaf) leaves.push_back(entries[k].leaf), begin.push_back(k);
        begin.push_back(n);
    }

    // The leaves the particles' tent weights reach: a particle's eight voxels lie in its own leaf or the next one
    // along each axis. Sorted, distinct.
    std::vector<openvdb::Coord> reachedLeaves() const {
        using openvdb::Coord;
        std::vector<Coord> targets;
        targets.reserve(leaves.size() * 8);
        for (const Coord& s : leaves)
            for (int c = 0; c < 8; ++c) targets.push_back(s + Coord(c & 1 ? 8 : 0, c & 2 ? 8 : 0, c & 4 ? 8 : 0));
        std::sort(targets.begin(), targets.end());
        targets.erase(std::unique(targets.begin(), targets.end()), targets.end());
        return targets;
    }
};

// One target leaf's sums: Σ w_i, Σ w_i v_i, Σ w_i ω_i per voxel (offset (x << 6) | (y << 3) | z).
struct LeafSums {
    std::array<float, 512> w;
    std::array<openvdb::Vec3s, 512> v, o;
    // Sums the tent weights of the particles binned in the leaves below and beside T; false if none reaches it.
    bool gather(const LeafBins& bins, const ParticleView& p, const openvdb::Coord& T, bool wantVelocity, bool wantOmega) {
        using openvdb::Coord;
        w.fill(0.f);
        v.fill(openvdb::Vec3s(0.f));
        o.fill(openvdb::Vec3s(0.f));
        bool any = false;
        for (int c = 0; c < 8; ++c) {
            const Coord S = T - Coord(c & 1 ? 8 : 0, c & 2 ? 8 : 0, c & 4 ? 8 : 0);
            const auto it = std::lower_bound(bins.leaves.begin(), bins.leaves.end(), S);
            if (it == bins.leaves.end() || *it != S) continue;
            const std::size_t si = std::size_t(it - bins.leaves.begin());
            for (std::size_t k = bins.begin[si]; k < bins.begin[si + 1]; ++k) {
                const std::uint32_t i = bins.entries[k].index;
                const openvdb::Vec3d q = bins.ip[i];
                const Coord base(int(std::floor(q[0])), int(std::floor(q[1])), int(std::floor(q[2])));
                const openvdb::Vec3d f = q - base.asVec3d();
                for (int corner = 0; corner < 8; ++corner) {
                    const int cx = corner & 1, cy = (corner >> 1) & 1, cz = (corner >> 2) & 1;
                    const Coord local = base + Coord(cx, cy, cz) - T;
                    if (local[0] < 0 || local[0] > 7 || local[1] < 0 || local[1] > 7 || local[2] < 0 || local[2] > 7)
                        continue;
                    const float wt = float((cx ? f[0] : 1 - f[0]) * (cy ? f[1] : 1 - f[1]) * (cz ? f[2] : 1 - f[2]));
                    if (wt <= 0.f) continue;
                    const int off = (local[0] << 6) | (local[1] << 3) | local[2];
                    w[off] += wt;
                    if (wantVelocity) v[off] += wt * toVdbS(p.velocity[i]);
                    if (wantOmega) o[off] += wt * toVdbS(p.omega[i]);
                    any = true;
                }
            }
        }
        return any;
    }
};

template <typename GridT, typename LeafT>
typename GridT::Ptr gridOfLeaves(std::vector<LeafT*>& leaves, const char* name, const openvdb::math::Transform& xform) {
    auto grid = GridT::create(typename GridT::ValueType(0.f));
    for (LeafT* l : leaves)
        if (l) grid->tree().addLeaf(l);  // the tree takes ownership
    grid->setName(name);
    grid->setTransform(xform.copy());
    return grid;
}

}  // namespace

FieldGrids buildFieldGrids(const ParticleView& p, double dx, bool wantVelocity, bool wantOmega, bool wantDensity) {
    initOpenVdb();
    using VLeaf = openvdb::Vec3STree::LeafNodeType;
    using FLeaf = openvdb::FloatTree::LeafNodeType;
    static_assert(VLeaf::DIM == 8 && FLeaf::DIM == 8, "the gather below assumes 8³ leaves");
    wantOmega = wantOmega && p.omega;
    const auto xform = openvdb::math::Transform::createLinearTransform(dx);
    const LeafBins bins(p, dx);
    const std::vector<openvdb::Coord> targets = bins.reachedLeaves();

    std::vector<VLeaf*> velLeaves(targets.size(), nullptr), omegaLeaves(targets.size(), nullptr);
    std::vector<FLeaf*> densityLeaves(targets.size(), nullptr);
    const float massPerVoxel = float(p.mass / (p.restDensity * dx * dx * dx));  // density grid value per unit weight
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, targets.size()), [&](const tbb::blocked_range<std::size_t>& r) {
        LeafSums sums;
        for (std::size_t t = r.begin(); t != r.end(); ++t) {
            const openvdb::Coord T = targets[t];
            if (!sums.gather(bins, p, T, wantVelocity, wantOmega)) continue;
            if (wantVelocity) velLeaves[t] = new VLeaf(T, openvdb::Vec3s(0.f), false);
            if (wantOmega) omegaLeaves[t] = new VLeaf(T, openvdb::Vec3s(0.f), false);
            if (wantDensity) densityLeaves[t] = new FLeaf(T, 0.f, false);
            for (openvdb::Index off = 0; off < 512; ++off) {
                if (sums.w[off] <= 0.f) continue;
                if (wantVelocity) velLeaves[t]->setValueOn(off, sums.v[off] / sums.w[off]);
                if (wantOmega) omegaLeaves[t]->setValueOn(off, sums.o[off] / sums.w[off]);
                if (wantDensity) densityLeaves[t]->setValueOn(off, sums.w[off] * massPerVoxel);
            }
        }
    });

    FieldGrids g;
    if (wantVelocity) {
        g.velocity = gridOfLeaves<openvdb::Vec3SGrid>(velLeaves, "vel", *xform);
        g.velocity->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
    }
    if (wantOmega) {
        g.omega = gridOfLeaves<openvdb::Vec3SGrid>(omegaLeaves, "omega", *xform);
        g.omega->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
    }
    if (wantDensity) {
        g.density = gridOfLeaves<openvdb::FloatGrid>(densityLeaves, "density", *xform);
        g.density->setGridClass(openvdb::GRID_FOG_VOLUME);
    }
    return g;
}

openvdb::points::PointDataGrid::Ptr buildPointsGrid(const ParticleView& p) {
    initOpenVdb();
    namespace pts = openvdb::points;
    std::vector<openvdb::Vec3s> x(p.size), v(p.size), omega(p.omega ? p.size : 0);
    std::vector<float> density(p.size), pscale(p.size, float(p.radius));
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, p.size), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            x[i] = toVdbS(p.position[i]);
            v[i] = toVdbS(p.velocity[i]);
            if (p.omega) omega[i] = toVdbS(p.omega[i]);
            density[i] = float(p.density[i]);
        }
    });
    // Voxels of 4r hold about eight particles of the resting lattice (spacing 2r); P is stored as 16-bit offsets
    // within its voxel (error ≤ 4r / 65535), Houdini's default.
    const auto xform = openvdb::math::Transform::createLinearTransform(4 * p.radius);
    const pts::PointAttributeVector<openvdb::Vec3s> positions(x);
    const auto index = openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(positions, *xform);
    auto grid = pts::createPointDataGrid<pts::FixedPointCodec<false>, pts::PointDataGrid>(*index, positions, *xform);
    auto& tree = grid->tree();
    auto addVector = [&](const char* name, const std::vector<openvdb::Vec3s>& values) {
        pts::appendAttribute<openvdb::Vec3s>(tree, name);
        pts::populateAttribute(tree, index->tree(), name, pts::PointAttributeVector<openvdb::Vec3s>(values));
    };
    auto addScalar = [&](const char* name, const std::vector<float>& values) {
        pts::appendAttribute<float>(tree, name);
        pts::populateAttribute(tree, index->tree(), name, pts::PointAttributeVector<float>(values));
    };
    addVector("v", v);
    if (p.omega) addVector("omega", omega);
    addScalar("density", density);
    addScalar("pscale", pscale);
    grid->setName("points");
    return grid;
}

SurfaceMesh meshSurface(const openvdb::FloatGrid& surface, double adaptivity) {
    SurfaceMesh m;
    openvdb::tools::volumeToMesh(surface, m.points, m.triangles, m.quads, 0.0, adaptivity);
    // OpenVDB's polygons wind clockwise seen from outside (φ > 0); renderers expect counter-clockwise.
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
    for (auto& q : m.quads) std::swap(q[1], q[3]);
    return m;
}

std::string encodeMeshPly(const SurfaceMesh& m) {
    std::string header = "ply\nformat binary_little_endian 1.0\ncomment swirl fluid surface, metres\nelement vertex " +
                         std::to_string(m.points.size()) +
                         "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                         std::to_string(m.triangles.size() + m.quads.size()) +
                         "\nproperty list uchar int vertex_indices\nend_header\n";
    std::string bytes = header;
    const std::size_t start = bytes.size();
    bytes.resize(start + m.points.size() * 12 + m.triangles.size() * 13 + m.quads.size() * 17);
    char* out = bytes.data() + start;
    for (const auto& pt : m.points) {
        std::memcpy(out, pt.asPointer(), 12);  // x86-64 is little-endian, as the header says
        out += 12;
    }
    auto face = [&](const unsigned* idx, unsigned char count) {
        *out++ = char(count);
        for (unsigned k = 0; k < count; ++k) {
            const std::int32_t i = std::int32_t(idx[k]);
            std::memcpy(out, &i, 4);
            out += 4;
        }
    };
    for (const auto& t : m.triangles) face(t.asPointer(), 3);
    for (const auto& q : m.quads) face(q.asPointer(), 4);
    return bytes;
}

std::string encodeMeshObj(const SurfaceMesh& m) {
    std::string s = "# swirl fluid surface, metres\n";
    s.reserve(m.points.size() * 40 + (m.triangles.size() + m.quads.size()) * 32);
    char line[128];
    for (const auto& p : m.points) {
        std::snprintf(line, sizeof line, "v %.7g %.7g %.7g\n", p[0], p[1], p[2]);
        s += line;
    }
    for (const auto& t : m.triangles) {
        std::snprintf(line, sizeof line, "f %u %u %u\n", t[0] + 1, t[1] + 1, t[2] + 1);
        s += line;
    }
    for (const auto& q : m.quads) {
        std::snprintf(line, sizeof line, "f %u %u %u %u\n", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1);
        s += line;
    }
    return s;
}

namespace {

// Blosc earns its time where the band's values repeat (a resting pool: half the bytes) and not where they do not
// (a 1M-particle splash frame: 3.7 % of its bytes for 80 of its 1,100 ms; docs/outputs.md).
constexpr double kBloscWorth = 0.1;      // the least share of the bytes Blosc must save
constexpr std::size_t kSampleEvery = 16;  // leaves

std::uint32_t fileCompression(const openvdb::GridPtrVec& grids, const std::string& mode) {
    const std::uint32_t plain = openvdb::io::COMPRESS_ACTIVE_MASK, blosc = plain | openvdb::io::COMPRESS_BLOSC;
    if (mode == "none") return plain;
    if (mode == "blosc") return blosc;
    std::size_t without = 0, with = 0;
    for (const auto& g : grids) {
        auto weigh = [&](const auto& grid) {
            without += sampledLeafBytes(grid, plain, kSampleEvery);
            with += sampledLeafBytes(grid, blosc, kSampleEvery);
        };
        if (auto f = openvdb::GridBase::constGrid<openvdb::FloatGrid>(g)) weigh(*f);
        else if (auto v = openvdb::GridBase::constGrid<openvdb::Vec3SGrid>(g)) weigh(*v);
        else return blosc;  // a points grid: its attributes are OpenVDB's to encode
    }
    return double(with) <= (1 - kBloscWorth) * double(without) ? blosc : plain;
}

}  // namespace

void writeVdb(std::ostream& os, const openvdb::GridPtrVec& grids, const FrameInfo& info, const std::string& compression) {
    initOpenVdb();
    openvdb::MetaMap meta;
    meta.insertMeta("frame", openvdb::Int32Metadata(info.frame));
    meta.insertMeta("time", openvdb::DoubleMetadata(info.time));
    meta.insertMeta("scene", openvdb::StringMetadata(info.scene));
    meta.insertMeta("particle_radius", openvdb::DoubleMetadata(info.particleRadius));
    openvdb::GridPtrVec written;
    for (const auto& g : grids) {
        for (auto it = meta.beginMeta(); it != meta.endMeta(); ++it) g->insertMeta(it->first, *it->second);
        written.push_back(withParallelEncoding(g));  // the same bytes, sooner
    }
    openvdb::io::Stream stream(os);
    stream.setCompression(fileCompression(grids, compression));
    stream.write(written, meta);
}

std::string encodeVdb(const openvdb::GridPtrVec& grids, const FrameInfo& info, const std::string& compression) {
    std::ostringstream os(std::ios_base::binary);
    writeVdb(os, grids, info, compression);
    return os.str();
}

openvdb::FloatGrid::Ptr writeVdbFrame(const ParticleView& p, const VdbSettings& s, const FrameInfo& info,
                                      const std::string& dir, StageTimer* stages) {
    auto surface = buildSurface(p, s.surface, stages);
    StageLaps laps(stages);
    openvdb::GridPtrVec grids{surface};
    if (s.velocity || s.omega || s.density) {
        FieldGrids f = buildFieldGrids(p, s.fieldVoxelSizeFor(p.radius), s.velocity, s.omega, s.density);
        if (f.velocity) grids.push_back(f.velocity);
        if (f.omega) grids.push_back(f.omega);
        if (f.density) grids.push_back(f.density);
        laps.lap("field grids");
    }
    // Half floats round each value to 11 significant bits: at most 0.05 % of |φ|, so the zero crossing moves by
    // far less than a voxel (docs/outputs.md).
    if (s.halfFloat)
        for (const auto& g : grids) g->setSaveFloatAsHalf(true);
    if (s.points) {
        grids.push_back(buildPointsGrid(p));
        laps.lap("points");
    }
    const std::filesystem::path d(dir);
    // Streamed to the file: building the 22 MB of a 1M-particle spray frame in a string first cost 60-165 ms of
    // its 245 ms encoding (the string's growth and copies; docs/performance.md).
    writeFileAtomically((d / frameFileName("fluid", info.frame, "vdb")).string(),
                        [&](std::ostream& os) { writeVdb(os, grids, info, s.compression); });
    laps.lap("encoding and writing");
    if (s.mesh != "none") {
        const SurfaceMesh m = meshSurface(*surface, s.meshAdaptivity);
        writeFileAtomically((d / frameFileName("fluid_mesh", info.frame, s.mesh)).string(),
                            s.mesh == "obj" ? encodeMeshObj(m) : encodeMeshPly(m));
        laps.lap("mesh");
    }
    return surface;
}

}  // namespace swirl
