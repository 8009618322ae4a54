#include "app/render/field_surface.h"

#include "app/render/level_set_pieces.h"
#include "app/render/redistance.h"
#include "app/render/vdb_leaf_table.h"

#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>

#include <tbb/parallel_sort.h>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include <atomic>
#include <limits>
#include <numeric>

namespace swirl::field_surface {

namespace {

// The particles sorted by cell, then index (a reproducible summation order for every sum over the candidates):
// a counting sort over the cells of the particles' bounding box where those are few (a body of water or a spray
// cloud fills its box), else a comparison sort of (cell, index) pairs (a few particles flung far apart).
std::vector<std::uint32_t> sortedByCell(const std::vector<Coord>& cell) {
    const std::size_t n = cell.size();
    std::vector<std::uint32_t> order(n);
    openvdb::CoordBBox box;
    for (const Coord& c : cell) box.expand(c);
    const Coord lo = box.min();
    std::size_t dim[3] = {0, 0, 0};  // the box's cells per axis (in 64 bits: a far particle's box may span 2³² cells)
    for (int a = 0; n > 0 && a < 3; ++a) dim[a] = std::size_t(std::int64_t(box.max()[a]) - std::int64_t(lo[a]) + 1);
    const double dense = double(dim[0]) * double(dim[1]) * double(dim[2]);
    if (n > 0 && dense <= 4.0 * double(n) + 4096) {
        auto id = [&](const Coord& c) {  // in (x, y, z) order
            return (std::size_t(c.x() - lo.x()) * dim[1] + std::size_t(c.y() - lo.y())) * dim[2] + std::size_t(c.z() - lo.z());
        };
        std::vector<std::uint32_t> start(std::size_t(dense) + 1, 0);
        for (const Coord& c : cell) ++start[id(c) + 1];
        std::partial_sum(start.begin(), start.end(), start.begin());
        for (std::size_t i = 0; i < n; ++i) order[start[id(cell[i])]++] = std::uint32_t(i);  // stable: by index
        return order;
    }
    std::vector<std::pair<Coord, std::uint32_t>> e(n);
    for (std::size_t i = 0; i < n; ++i) e[i] = {cell[i], std::uint32_t(i)};
    tbb::parallel_sort(e.begin(), e.end());
    for (std::size_t k = 0; k < n; ++k) order[k] = e[k].second;
    return order;
}

}  // namespace

CellIndex::CellIndex(const ParticleView& p, double R) : p_(p), R_(R) {
    std::vector<Coord> cell(p.size);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, p.size), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) cell[i] = cellOf(position(i));
    });
    order_ = sortedByCell(cell);
    for (std::size_t k = 0; k < order_.size(); ++k) {
        const Coord& c = cell[order_[k]];
        if (k == 0 || c != cells_.back()) {
            if (cells_.empty() || c.x() != cells_.back().x() || c.y() != cells_.back().y())
                columns_.emplace_back(c.x(), c.y()), columnBegin_.push_back(cells_.size());
            cells_.push_back(c), begin_.push_back(k);
        }
    }
    begin_.push_back(order_.size());
    columnBegin_.push_back(cells_.size());
    x_.resize(order_.size()), y_.resize(order_.size()), z_.resize(order_.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, order_.size()), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t k = r.begin(); k != r.end(); ++k) {
            const Vec3& x = p.position[order_[k]];
            x_[k] = x[0], y_[k] = x[1], z_[k] = x[2];
        }
    });
}

// Σ_j k(|x_j − x|² / R²) and Σ_j k (x_j − x) over the resting lattice of spacing 2r, outer layer at z = 0 when
// halfSpace (else the full lattice), for x = (u, v, h) in units of r.
void latticeSums(double Rr, double u, double v, double h, bool halfSpace, double& sum, V3& moment) {
    const int n = int(std::ceil(Rr / 2)) + 2;
    sum = 0;
    moment = V3(0.0);
    for (int i = -n; i <= n; ++i)
        for (int j = -n; j <= n; ++j)
            for (int k = -n; k <= (halfSpace ? 0 : n); ++k) {
                const V3 d(2 * i - u, 2 * j - v, 2 * k - h);
                const double w = kernel(d.lengthSqr() / (Rr * Rr));
                sum += w;
                moment += w * d;
            }
}

// The kernel sum at a particle of the full resting lattice (itself included).
double fullLatticeSum(double Rr) {
    double sum;
    V3 m;
    latticeSums(Rr, 0, 0, 0, false, sum, m);
    return sum;
}

// Σ_j k(|x_j − x| / R) and Σ_j k(…) (x_j − x) over the candidates (R⁻² = invR2, m⁻²): eight candidates at a time
// with AVX-512, else one at a time.
void kernelSums(const CellIndex::Candidates& c, const V3& x, double invR2, double& sum, V3& moment) {
    std::size_t j = 0;
    sum = 0, moment = V3(0.0);
#if defined(__AVX512F__)
    const __m512d px = _mm512_set1_pd(x[0]), py = _mm512_set1_pd(x[1]), pz = _mm512_set1_pd(x[2]);
    const __m512d inv = _mm512_set1_pd(invR2), one = _mm512_set1_pd(1.0);
    __m512d s = _mm512_setzero_pd(), mx = s, my = s, mz = s;
    for (; j < c.size(); j += 8) {
        const __mmask8 in = j + 8 <= c.size() ? __mmask8(0xff) : __mmask8((1u << (c.size() - j)) - 1);
        const __m512d dx = _mm512_sub_pd(_mm512_maskz_loadu_pd(in, &c.x[j]), px);
        const __m512d dy = _mm512_sub_pd(_mm512_maskz_loadu_pd(in, &c.y[j]), py);
        const __m512d dz = _mm512_sub_pd(_mm512_maskz_loadu_pd(in, &c.z[j]), pz);
        const __m512d s2 = _mm512_mul_pd(_mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx))), inv);
        const __mmask8 near = _mm512_mask_cmp_pd_mask(in, s2, one, _CMP_LT_OQ);
        const __m512d t = _mm512_sub_pd(one, s2);
        const __m512d w = _mm512_maskz_mul_pd(near, _mm512_mul_pd(t, t), t);
        s = _mm512_add_pd(s, w);
        mx = _mm512_fmadd_pd(w, dx, mx), my = _mm512_fmadd_pd(w, dy, my), mz = _mm512_fmadd_pd(w, dz, mz);
    }
    sum = vdb_leaves::sumLanes(s);
    moment = V3(vdb_leaves::sumLanes(mx), vdb_leaves::sumLanes(my), vdb_leaves::sumLanes(mz));
#endif
    for (; j < c.size(); ++j) {
        const V3 d(c.x[j] - x[0], c.y[j] - x[1], c.z[j] - x[2]);
        const double s2 = d.lengthSqr() * invR2;
        if (s2 >= 1) continue;
        const double w = kernel(s2);
        sum += w;
        moment += w * d;
    }
}

// The leaves the steps can reach are created first (the seeds' leaves and their 26 neighbours, while cube +
// diamond < 8), then each step is one pass over all of them, a cube step as one pass per axis: OpenVDB's own
// steps each change the tree's topology and took most of the band mask's time.
void dilateMask(openvdb::MaskGrid& mask, int cube, int diamond) {
    using namespace vdb_leaves;
    using MaskLeaf = openvdb::MaskTree::LeafNodeType;
    auto& tree = mask.tree();
    if (cube + diamond >= int(MaskLeaf::DIM)) {
        openvdb::tools::dilateActiveValues(tree, cube, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
        openvdb::tools::dilateActiveValues(tree, diamond, openvdb::tools::NN_FACE, openvdb::tools::IGNORE_TILES);
        return;
    }
    std::vector<Coord> seeded;
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) seeded.push_back(leaf->origin());
    const int d = int(MaskLeaf::DIM);
    for (const Coord& o : seeded)
        for (int i = -1; i <= 1; ++i)
            for (int j = -1; j <= 1; ++j)
                for (int k = -1; k <= 1; ++k) tree.touchLeaf(o + Coord(i * d, j * d, k * d));
    std::vector<MaskLeaf*> leaves;
    for (auto leaf = tree.beginLeaf(); leaf; ++leaf) leaves.push_back(leaf.getLeaf());
    LeafOrigins byOrigin;
    FaceNeighbours next;
    faceNeighbours(leaves, byOrigin, next);
    std::vector<LeafMask> bits(leaves.size()), step(leaves.size());
    for (std::size_t l = 0; l < leaves.size(); ++l) bits[l] = leaves[l]->getValueMask();
    auto pass = [&](auto dilate) {
        tbb::parallel_for(std::size_t(0), leaves.size(), [&](std::size_t l) { step[l] = dilate(l); });
        bits.swap(step);
    };
    for (int s = 0; s < cube; ++s)
        for (int axis = 0; axis < 3; ++axis) pass([&](std::size_t l) { return axisDilation(next, bits, l, axis); });
    for (int s = 0; s < diamond; ++s) pass([&](std::size_t l) { return faceDilation(next, bits, l); });
    for (std::size_t l = 0; l < leaves.size(); ++l) leaves[l]->setValueMask(bits[l]);
    openvdb::tools::pruneInactive(tree);  // the leaves the steps did not reach
}

namespace {

// A dilation that covers the ball of n voxels with the fewest voxels: `cube` steps over the 26 neighbours (a cube
// of half width cube) then `diamond` steps over the 6 face neighbours (|x|₁ ≤ diamond); their sum holds the
// voxels p with Σ_a max(0, |p_a| − cube) ≤ diamond. For n = 6: 2 and 4, 1,117 voxels around a lone seed against
// the cube's 2,197 (the ball itself has 925), so a spray frame rasterises about half the voxels.
std::pair<int, int> ballDilation(int n) {
    auto covers = [n](int cube, int diamond) {
        for (int x = 0; x <= n; ++x)
            for (int y = 0; y <= n; ++y)
                for (int z = 0; z <= n; ++z)
                    if (x * x + y * y + z * z <= n * n &&
                        std::max(0, x - cube) + std::max(0, y - cube) + std::max(0, z - cube) > diamond)
                        return false;
        return true;
    };
    auto size = [n](int cube, int diamond) {
        long count = 0;
        for (int x = -2 * n; x <= 2 * n; ++x)
            for (int y = -2 * n; y <= 2 * n; ++y)
                for (int z = -2 * n; z <= 2 * n; ++z)
                    count += std::max(0, std::abs(x) - cube) + std::max(0, std::abs(y) - cube) +
                                 std::max(0, std::abs(z) - cube) <= diamond;
        return count;
    };
    std::pair<int, int> best{n, 0};
    for (int cube = 0; cube < n; ++cube) {
        int diamond = n - cube;
        while (!covers(cube, diamond)) ++diamond;
        if (size(cube, diamond) < size(best.first, best.second)) best = {cube, diamond};
    }
    return best;
}

// Seeds the band: the voxels of particles missing neighbours on some side, then dilated by a ball of `voxels`
// (ballDilation) so that the mask covers the surface's band on both sides. A particle seeds when its kernel sum
// is below 90 % of the full lattice's (a resting block's faces have about 80 %, its edges and spray less) or when
// the kernel-weighted mean of its neighbours lies more than 0.2 r from it: in a settled pool the packing is denser
// than the lattice (nearest neighbours at 1.6–1.9 r), so the top layer's sum reaches 91–93 % of the lattice's
// while its mean neighbour sits about 0.4 r below it; interior particles' means lie within 0.1 r.
openvdb::MaskGrid::Ptr bandMask(const ParticleView& p, const CellIndex& cells, const openvdb::math::Transform& xf,
                                double Rr, int voxels, std::vector<char>& seed) {
    const double threshold = 0.9 * fullLatticeSum(Rr);
    const double shift2 = std::pow(0.2 * p.radius, 2);
    seed.assign(p.size, 0);
    const double R2 = cells.radius() * cells.radius();
    cells.forEachCellWithCandidates([&](std::size_t first, std::size_t last, const CellIndex::Candidates& candidates) {
        for (std::size_t k = first; k < last; ++k) {
            const std::uint32_t i = cells.order()[k];
            double sum;
            V3 moment;
            kernelSums(candidates, cells.slotPosition(k), 1 / R2, sum, moment);
            seed[i] = sum < threshold || (moment / sum).lengthSqr() > shift2;
        }
    });
    auto mask = openvdb::MaskGrid::create(false);
    mask->setTransform(xf.copy());
    auto acc = mask->getAccessor();
    for (std::size_t i = 0; i < p.size; ++i)
        if (seed[i]) acc.setValueOn(xf.worldToIndexCellCentered(cells.position(i)));
    const auto [cube, diamond] = ballDilation(voxels);
    dilateMask(*mask, cube, diamond);
    return mask;
}

// The level set's background becomes band: the root's, and its inactive tiles by sign (what OpenVDB's
// changeLevelSetBackground does at the root). Below the root it need not: the signed flood fill that follows
// rewrites every inactive value of the nodes and leaves from the signs of the active ones, so that tool's pass over
// every leaf (a fifth of a trim) would only be overwritten.
void setRootBackground(openvdb::FloatTree& tree, float band) {
    auto& root = tree.root();
    for (auto it = root.beginValueOff(); it; ++it) it.setValue(*it < 0 ? -band : band);
    root.setBackground(band, false);
}

// The active voxels of `leaf` with |φ| ≥ band become inactive ±band; returns the sign of the last of them in voxel
// order (0 if none). With AVX-512, 16 voxels at a time.
int trimLeafToBand(openvdb::FloatTree::LeafNodeType& leaf, float band) {
    int sign = 0;
#if defined(__AVX512F__)
    using Word = vdb_leaves::LeafMask::Word;
    float* phi = leaf.buffer().data();
    auto& active = leaf.getValueMask();
    const __m512 limit = _mm512_set1_ps(band);
    for (int i = 0; i < vdb_leaves::kLeafVoxels; i += 16) {
        const __mmask16 on = vdb_leaves::sixteenOf(active, i);
        if (on == 0) continue;
        const __m512 v = _mm512_loadu_ps(phi + i);
        const __mmask16 off = on & _mm512_cmp_ps_mask(_mm512_abs_ps(v), limit, _CMP_GE_OQ);
        if (off == 0) continue;
        // ±band with v's sign (v is never −0 here: |v| ≥ band > 0), the last trimmed voxel's sign kept.
        _mm512_mask_storeu_ps(phi + i, off, vdb_leaves::withSignOf(limit, v));
        active.getWord<Word>(openvdb::Index(i >> 6)) &= ~(Word(off) << (i & 63));
        sign = phi[i + 31 - __builtin_clz(unsigned(off))] < 0 ? -1 : 1;
    }
#else
    for (auto v = leaf.beginValueOn(); v; ++v)
        if (std::abs(*v) >= band) sign = *v < 0 ? -1 : 1, v.setValueOff(), v.setValue(sign * band);
#endif
    return sign;
}

// Keeps the voxels within `band` of the zero crossing active; the rest become ±band, signs filled inwards. A leaf
// left with no active voxel is filled with the sign of those it had (the flood fill would take the sign of its
// first voxel, which may never have been active: the band mask's leaves where it ends inside the water). The
// leaves are flood-filled here, as trimmed; OpenVDB's signed flood fill then does the nodes above them.
void trimToBand(openvdb::FloatGrid& grid, float band) {
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid.tree());
    tbb::parallel_for(leaves.leafRange(), [&](const LeafRange& range) {
        for (auto leaf = range.begin(); leaf; ++leaf) {
            const int sign = trimLeafToBand(*leaf, band);
            if (sign != 0 && leaf->isEmpty()) leaf->fill(sign * band, false);  // what the fill would leave there
            else floodFillLeaf(*leaf, band);
        }
    });
    setRootBackground(grid.tree(), band);
    openvdb::tools::signedFloodFill(grid.tree(), /*threaded=*/true, /*grainSize=*/1, /*minLevel=*/1);
    openvdb::tools::pruneLevelSet(grid.tree());
}

// φ_T(x) = min over the tanks of max_a max(lo_a − x_a, x_a − hi_a): < 0 inside a tank, the distance to its
// faces inside (and a lower bound on the distance outside, enough for the band).
double tankDistance(const std::vector<Aabb>& tanks, const V3& x) {
    double d = std::numeric_limits<double>::max();
    for (const Aabb& t : tanks) {
        double e = -std::numeric_limits<double>::max();
        for (int a = 0; a < 3; ++a) e = std::max({e, t.min[a] - x[a], x[a] - t.max[a]});
        d = std::min(d, e);
    }
    return d;
}

// φ = max(φ, φ_T) at voxel ijk, φ_T clamped to band: the surface stays inside the tanks, so water meets a wall at
// the wall's face (where the fluid blocks and the boundary samples put it) and the volume a rounded side would
// put beyond the wall is not taken from the top. Returns whether φ changed.
bool clipVoxelToTanks(float& phi, const Coord& ijk, const openvdb::math::Transform& xf, const std::vector<Aabb>& tanks,
                      float band) {
    if (tanks.empty()) return false;
    const float wall = float(std::min(double(band), tankDistance(tanks, xf.indexToWorld(ijk))));
    if (wall <= phi) return false;
    phi = wall;
    return true;
}

// clipVoxelToTanks on every active voxel.
void clipToTanks(openvdb::FloatGrid& grid, const std::vector<Aabb>& tanks, float band) {
    if (tanks.empty()) return;
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid.tree());
    tbb::parallel_for(leaves.leafRange(), [&](const LeafRange& range) {
        for (auto leaf = range.begin(); leaf; ++leaf)
            for (auto v = leaf->beginValueOn(); v; ++v) {
                float phi = *v;
                if (clipVoxelToTanks(phi, v.getCoord(), grid.transform(), tanks, band)) v.setValue(phi);
            }
    });
}

// The particles' own volume Σ m / ρ_i (m³) per piece: a particle belongs to the piece whose inside holds the
// centre of its voxel, or else to the piece its voxel borders in the band (a particle in a wall's rounded corner
// at voxel r: without it the pool in its tank missed 0.9 % of its particles' volume).
std::vector<double> particleVolumePerPiece(const ParticleView& p, const LevelSetPieces& pieces,
                                           const openvdb::math::Transform& xf) {
    std::vector<std::uint32_t> owner(p.size);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, p.size), [&](const tbb::blocked_range<std::size_t>& r) {
        LevelSetPieces::Lookup pieceAt(pieces);
        for (std::size_t i = r.begin(); i != r.end(); ++i)
            owner[i] = pieceAt(xf.worldToIndexCellCentered(V3(p.position[i][0], p.position[i][1], p.position[i][2])));
    });
    std::vector<double> volume(pieces.count(), 0.0);
    for (std::size_t i = 0; i < p.size; ++i)
        if (owner[i] != LevelSetPieces::kNone)
            volume[owner[i]] += p.mass / (p.density ? double(p.density[i]) : p.restDensity);
    return volume;
}

// φ − δ_s on every voxel of piece s, then clipped to the tanks (clamped to ±band; a piece with δ_s = 0 is left as it
// is, clipped already); returns per piece whether the clip changed any of its voxels.
std::vector<std::uint8_t> shiftPieces(const LevelSetPieces& pieces, const std::vector<float>& delta,
                                      const openvdb::math::Transform& xf, const std::vector<Aabb>& tanks, float band) {
    std::vector<std::atomic<std::uint8_t>> clipped(pieces.count());
    pieces.forEachLabelledVoxel([&](std::uint32_t s, const Coord& ijk, float& phi) {
        if (delta[s] == 0) return;  // already clipped: the clip would change nothing
        phi -= delta[s];
        if (clipVoxelToTanks(phi, ijk, xf, tanks, band)) clipped[s].store(1, std::memory_order_relaxed);
    });
    return std::vector<std::uint8_t>(clipped.begin(), clipped.end());
}

// Offsets each connected piece along its normal, φ_s − δ_s with δ_s = (V_particles − V_s) / A_s (one Newton
// step of V(δ) ≈ V_s + A_s δ; |δ_s| ≤ maxOffset, m), so that each body of water, each sheet and each drop
// encloses the volume of its own particles. The kernel average rounds every convex edge and corner over about R
// (a resting block loses 3.6 %) and blows a lone particle up to a sphere of r̄ = 1.5 r (1.8× its volume); a
// constraint per piece, not over the whole fluid, keeps the spray's excess from sinking the pool's surface.
// A piece clipped by a tank moves only where it is free: its walls stay on the tank's faces, so the step is
// measured once more after clipping and the rest divided by the free area, A_free = (V(δ) − V_s) / δ; its free
// surface may then move up to 2 maxOffset in all (a settled pool in its tank needs 0.69 r: before the offset it
// encloses 2.5 % less than its particles), where the band outside it is thinner than the final one by what the
// offset exceeds maxOffset.
// Needs a sign-filled grid whose band is at least maxOffset wider than the final one.
void conserveVolumePerPiece(openvdb::FloatGrid& grid, const ParticleView& p, double maxOffset,
                            const std::vector<Aabb>& tanks, float band, StageLaps& laps) {
    const LevelSetPieces pieces(grid);
    laps.lap("pieces: labels");
    if (pieces.count() == 0) return;
    const std::vector<double> target = particleVolumePerPiece(p, pieces, grid.transform());
    laps.lap("pieces: particles' volumes");
    const std::vector<LevelSetPieces::Measure> before = pieces.measure();
    laps.lap("pieces: measures");
    std::vector<float> delta(pieces.count(), 0.f);
    for (std::size_t s = 0; s < delta.size(); ++s)  // a piece with no particle inside is left as it is
        if (target[s] > 0 && before[s].area > 0)
            delta[s] = float(std::clamp((target[s] - before[s].volume) / before[s].area, -maxOffset, maxOffset));
    const std::vector<std::uint8_t> clipped = shiftPieces(pieces, delta, grid.transform(), tanks, band);
    laps.lap("pieces: shifts");
    std::vector<std::uint8_t> remeasure(pieces.count());  // the clipped pieces that moved
    for (std::size_t s = 0; s < remeasure.size(); ++s) remeasure[s] = clipped[s] && delta[s] != 0;
    if (std::find(remeasure.begin(), remeasure.end(), 1) == remeasure.end()) return;
    const std::vector<LevelSetPieces::Measure> after = pieces.measure(&remeasure);
    laps.lap("pieces: measures");
    std::vector<float> rest(pieces.count(), 0.f);
    for (std::size_t s = 0; s < rest.size(); ++s) {
        if (!remeasure[s]) continue;
        const double freeArea = (after[s].volume - before[s].volume) / delta[s];
        if (freeArea > 0.05 * before[s].area)
            rest[s] = float(std::clamp(delta[s] + (target[s] - after[s].volume) / freeArea, -2 * maxOffset, 2 * maxOffset) - delta[s]);
    }
    shiftPieces(pieces, rest, grid.transform(), tanks, band);
    laps.lap("pieces: shifts");
}

}  // namespace

openvdb::FloatGrid::Ptr gridOnMask(const openvdb::MaskGrid& mask, float band) {
    auto grid = openvdb::FloatGrid::create(band);
    grid->setTransform(mask.transform().copy());
    grid->tree().topologyUnion(mask.tree());
    return grid;
}

void floodFillLeaf(openvdb::FloatTree::LeafNodeType& leaf, float band) {
    using namespace vdb_leaves;
    using Word = LeafMask::Word;
    float* phi = leaf.buffer().data();
    const LeafMask& active = leaf.getValueMask();
    const openvdb::Index first = active.findFirstOn();
    if (first >= LeafMask::SIZE) return leaf.fill(phi[0] < 0 ? -band : band);
    const LeafMask negative = voxelsWhere([&](int i) { return phi[i] < 0; });
    LeafMask inside;  // where an inactive voxel takes −band
    bool xInside = phi[first] < 0;
    for (openvdb::Index x = 0; x < 8; ++x) {
        const Word a = active.getWord<Word>(x), n = negative.getWord<Word>(x) & a;
        Word starts = 0;  // each row's starting sign at its z = 0 bit
        if (a & 1) xInside = n & 1;
        bool yInside = xInside;
        for (int y = 0; y < 8; ++y) {
            if (a >> (8 * y) & 1) yInside = n >> (8 * y) & 1;
            starts |= Word(yInside) << (8 * y);
        }
        // Each position takes the sign of the nearest active position below it in its row (or the row's start):
        // a segmented scan in three doubling steps, no shift crossing a row.
        Word value = ((n << 1) & kNotZ0) | starts, known = ((a << 1) & kNotZ0) | kZ0;
        for (int k = 1; k < 8; k *= 2) {
            const Word inRow = kZ0 * Word((0xff << k) & 0xff);  // each row's bits but its k lowest
            value = (value & known) | ((value << k) & inRow & ~known);
            known |= (known << k) & inRow;
        }
        inside.getWord<Word>(x) = value & ~a;
    }
    const LeafMask outside = !(active | inside);
    int i = 0;
#if defined(__AVX512F__)
    const __m512 in = _mm512_set1_ps(-band), out = _mm512_set1_ps(band);
    for (; i < kLeafVoxels; i += 16) {
        _mm512_mask_storeu_ps(phi + i, sixteenOf(inside, i), in);
        _mm512_mask_storeu_ps(phi + i, sixteenOf(outside, i), out);
    }
#endif
    for (; i < kLeafVoxels; ++i)
        if (!active.isOn(openvdb::Index(i))) phi[i] = inside.isOn(openvdb::Index(i)) ? -band : band;
}

openvdb::FloatGrid::Ptr buildFieldSurface(const ParticleView& p, double dx, double halfWidth, double R, double reach,
                                          const std::vector<Aabb>& tanks, const PhiStage& phi, StageTimer* stages) {
    const float band = float(halfWidth * dx);
    StageLaps laps(stages);
    openvdb::FloatGrid::Ptr grid;
    if (p.size == 0) {
        grid = openvdb::createLevelSet<openvdb::FloatGrid>(dx, halfWidth);
    } else {
        const auto xf = openvdb::math::Transform::createLinearTransform(dx);
        // The largest volume offset (m): zhu_bridson's lone particle needs −0.26 r (r̄ = 1.5 r down to the radius of
        // (2r)³).
        const double maxOffset = 0.5 * p.radius;
        const float wideBand = float(band + maxOffset);  // so that the offset band still spans ±band
        {  // the cell index and the mask are freed before the later stages' peak
            const CellIndex cells(p, R);
            laps.lap("cell index");
            // Outwards the mask must reach `reach` plus the wide band beyond a seed's voxel.
            const int voxels = int(std::ceil((reach + wideBand) / dx)) + 1;
            std::vector<char> seeds;
            const auto mask = bandMask(p, cells, *xf, R / p.radius, voxels, seeds);
            laps.lap("band mask");
            grid = phi(cells, *mask, seeds, wideBand);
            laps.lap("phi");
            // The mask's leaves freed on this thread, which allocated them: OpenVDB's tree frees its leaves in
            // parallel, and the other thread's frees into this thread's heap took 11 ms against 4.
            std::vector<openvdb::MaskTree::LeafNodeType*> leaves;
            mask->tree().stealNodes(leaves);
            for (auto* leaf : leaves) delete leaf;
        }
        laps.lap("freeing the cell index and mask");
        // The raw φ is not a distance: solve |∇φ| = 1 from the zero crossing over the active voxels, without
        // moving the crossing and without a surface where the mask ends inside.
        redistanceNarrowBand(*grid, wideBand);
        laps.lap("redistancing");
        clipToTanks(*grid, tanks, wideBand);
        trimToBand(*grid, wideBand);
        laps.lap("clip and trim");
        conserveVolumePerPiece(*grid, p, maxOffset, tanks, wideBand, laps);
        trimToBand(*grid, band);
        laps.lap("final trim");
    }
    grid->setName("surface");
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    return grid;
}

}  // namespace swirl::field_surface
