#include "app/output/redistance.h"

#include "app/output/vdb_leaf_table.h"

#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace swirl {

namespace {

using namespace vdb_leaves;
constexpr float kUnknown = std::numeric_limits<float>::max();

// Godunov's update: the largest x with Σ_a max(0, x − a_a)² = h², a sorted ascending (Zhao 2005, eq. 2.4).
inline float godunov(std::array<float, 3> a, float h) {
    std::sort(a.begin(), a.end());
    const double a1 = a[0], a2 = a[1], a3 = a[2], hh = h;
    double x = a1 + hh;
    if (x <= a2) return float(x);
    x = 0.5 * (a1 + a2 + std::sqrt(2 * hh * hh - (a1 - a2) * (a1 - a2)));
    if (x <= a3) return float(x);
    const double s = a1 + a2 + a3, q = a1 * a1 + a2 * a2 + a3 * a3;
    return float((s + std::sqrt(std::max(0.0, s * s - 3 * (q - hh * hh)))) / 3);
}

// The interface voxels' first-order distances h / √(Σ_a 1/d_a²) (signed), per leaf, from the input φ; the
// inactive neighbours are unknown. Each leaf's list is sorted by voxel offset.
using InterfaceValues = std::vector<std::vector<std::pair<openvdb::Index, float>>>;
InterfaceValues interfaceValues(const LeafTable& t, float h) {
    InterfaceValues out(t.leaves.size());
    tbb::parallel_for(tbb::blocked_range<int>(0, int(t.leaves.size()), 16), [&](const tbb::blocked_range<int>& r) {
        for (int l = r.begin(); l != r.end(); ++l) {
            for (auto v = t.leaves[std::size_t(l)]->cbeginValueOn(); v; ++v) {
                const int i = int(v.pos());
                const float phi = *v;
                double sum = 0;
                for (int axis = 0; axis < 3; ++axis) {
                    double d = std::numeric_limits<double>::max();
                    for (int k = 2 * axis; k < 2 * axis + 2; ++k) {
                        const int n = neighbour(t, l, i, k);
                        if (n < 0) continue;
                        const Leaf& nl = *t.leaves[std::size_t(n / kLeafVoxels)];
                        const openvdb::Index ni = openvdb::Index(n % kLeafVoxels);
                        if (!nl.isValueOn(ni)) continue;  // unknown, not outside
                        const float phin = nl.getValue(ni);
                        if ((phi < 0) == (phin < 0)) continue;
                        d = std::min(d, std::abs(double(phi) / (double(phi) - double(phin))));
                    }
                    if (d < std::numeric_limits<double>::max()) sum += 1 / (d * d);
                }
                if (phi == 0 || sum > 0)
                    out[std::size_t(l)].push_back({v.pos(), phi == 0 ? 0.f : std::copysign(float(h / std::sqrt(sum)), phi)});
            }
        }
    });
    return out;
}

// A leaf's |φ| padded by one voxel on each face with its face neighbours' (10³, unknown where there is no leaf),
// so that the sweep reads the six neighbours at fixed strides.
struct PaddedLeaf {
    static constexpr int kX = 100, kY = 10, kZ = 1;
    static constexpr int at(int x, int y, int z) { return (x + 1) * kX + (y + 1) * kY + (z + 1) * kZ; }
    std::array<float, 1000> m;

    void load(const LeafTable& t, const std::vector<float*>& values, std::size_t l) {
        m.fill(kUnknown);
        const float* v = values[l];
        for (int x = 0; x < 8; ++x)
            for (int y = 0; y < 8; ++y)
                for (int z = 0; z < 8; ++z) m[std::size_t(at(x, y, z))] = std::abs(v[x * 64 + y * 8 + z]);
        for (int k = 0; k < 6; ++k) {
            const int n = t.next[l][std::size_t(k)];
            if (n < 0) continue;
            const float* w = values[std::size_t(n)];
            const int axis = k >> 1, from = (k & 1) ? 0 : 7, to = (k & 1) ? 8 : -1;
            for (int a = 0; a < 8; ++a)
                for (int b = 0; b < 8; ++b) {
                    int src[3], dst[3];
                    src[axis] = from, dst[axis] = to;
                    src[(axis + 1) % 3] = dst[(axis + 1) % 3] = a;
                    src[(axis + 2) % 3] = dst[(axis + 2) % 3] = b;
                    m[std::size_t(at(dst[0], dst[1], dst[2]))] = std::abs(w[src[0] * 64 + src[1] * 8 + src[2]]);
                }
        }
    }
};

// Gauss–Seidel sweeps of Godunov updates in place, leaf colour by leaf colour: the 8 colours of (x, y, z) leaf
// parity, so that no two leaves swept at once share a face and the result does not depend on the threads. Each
// leaf's voxels are visited in offset order, reversed every other sweep; a leaf none of whose face neighbours
// (nor itself) changed in the last sweep is skipped. A value keeps its sign; its magnitude only decreases;
// values ≥ band stay unknown (no value below the band depends on them). Returns whether any voxel changed.
bool sweep(const LeafTable& t, const std::vector<float*>& values, const std::vector<openvdb::util::NodeMask<3>>& free,
           const std::vector<std::vector<int>>& byColour, float h, float band, bool reverse,
           std::vector<std::uint8_t>& changed) {
    const std::vector<std::uint8_t> before = changed;
    auto nearChange = [&](std::size_t l) {
        if (before[l]) return true;
        for (int n : t.next[l])
            if (n >= 0 && before[std::size_t(n)]) return true;
        return false;
    };
    using P = PaddedLeaf;
    for (const std::vector<int>& colour : byColour)
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, colour.size(), 8), [&](const tbb::blocked_range<std::size_t>& r) {
            P block;
            for (std::size_t c = r.begin(); c != r.end(); ++c) {
                const std::size_t l = std::size_t(colour[c]);
                changed[l] = 0;
                if (!nearChange(l) || free[l].isOff()) continue;
                block.load(t, values, l);
                float* phi = values[l];
                for (int k = 0; k < kLeafVoxels; ++k) {
                    const int i = reverse ? kLeafVoxels - 1 - k : k;
                    if (!free[l].isOn(openvdb::Index(i))) continue;
                    const int b = P::at(i >> 6, (i >> 3) & 7, i & 7);
                    const std::array<float, 3> a = {std::min(block.m[std::size_t(b - P::kX)], block.m[std::size_t(b + P::kX)]),
                                                    std::min(block.m[std::size_t(b - P::kY)], block.m[std::size_t(b + P::kY)]),
                                                    std::min(block.m[std::size_t(b - P::kZ)], block.m[std::size_t(b + P::kZ)])};
                    if (std::min({a[0], a[1], a[2]}) + h >= band) continue;  // nothing known close enough
                    const float x = godunov(a, h);
                    if (x < band && x < block.m[std::size_t(b)])
                        block.m[std::size_t(b)] = x, phi[i] = std::copysign(x, phi[i]), changed[l] = 1;
                }
            }
        });
    return std::find(changed.begin(), changed.end(), 1) != changed.end();
}

}  // namespace

void redistanceNarrowBand(openvdb::FloatGrid& grid, float band) {
    const float h = float(grid.voxelSize()[0]);
    const float background = grid.background();
    const LeafTable t = leafTable(grid.tree());
    const InterfaceValues onInterface = interfaceValues(t, h);
    // In place: the interface voxels take their distances (and are frozen), every other voxel of a leaf, active
    // or not, becomes ±unknown (inactive voxels are read as unknown and restored at the end).
    std::vector<float*> values(t.leaves.size());
    std::vector<openvdb::util::NodeMask<3>> frozen(t.leaves.size());
    std::vector<std::vector<int>> byColour(8);
    for (std::size_t l = 0; l < t.leaves.size(); ++l) {
        const openvdb::Coord o = t.leaves[l]->origin() >> 3;
        byColour[std::size_t((o.x() & 1) | (o.y() & 1) << 1 | (o.z() & 1) << 2)].push_back(int(l));
    }
    tbb::parallel_for(std::size_t(0), t.leaves.size(), [&](std::size_t l) {
        values[l] = t.leaves[l]->buffer().data();
        for (int i = 0; i < kLeafVoxels; ++i) values[l][i] = std::copysign(kUnknown, values[l][i]);
        for (const auto& [i, d] : onInterface[l]) values[l][i] = d, frozen[l].setOn(i);
    });
    // Each update adds at least h/√3 to the least neighbour it uses, so a value below the band is final after
    // ⌈√3 band / h⌉ + 1 sweeps (Gauss–Seidel needs at most as many as Jacobi: its values are never larger).
    const int maxSweeps = int(std::ceil(std::sqrt(3.0) * band / h)) + 1;
    std::vector<openvdb::util::NodeMask<3>> free(t.leaves.size());
    for (std::size_t l = 0; l < t.leaves.size(); ++l) free[l] = t.leaves[l]->getValueMask() & !frozen[l];
    std::vector<std::uint8_t> changed(t.leaves.size(), 1);
    for (int s = 0; s < maxSweeps && sweep(t, values, free, byColour, h, band, s % 2 == 1, changed); ++s) {
    }
    tbb::parallel_for(std::size_t(0), t.leaves.size(), [&](std::size_t l) {
        const Leaf& leaf = *t.leaves[l];
        for (int i = 0; i < kLeafVoxels; ++i)
            values[l][i] = leaf.isValueOn(openvdb::Index(i)) ? std::copysign(std::min(std::abs(values[l][i]), band), values[l][i])
                                                             : background;
    });
}

}  // namespace swirl
