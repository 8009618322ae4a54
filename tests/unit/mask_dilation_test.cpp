// The band mask's dilation (field_surface::dilateMask, app/render/field_surface.h) gives exactly the voxels of
// OpenVDB's dilateActiveValues, cube steps over the 26 neighbours then diamond steps over the 6 face neighbours:
// seeds scattered over many leaves, clustered inside one, and on leaf faces, edges and corners (where the bits
// cross into the neighbouring leaves).
#include "app/render/field_surface.h"

#include <openvdb/tools/Morphology.h>

#include <gtest/gtest.h>

#include <random>

namespace {

openvdb::MaskGrid::Ptr seeds(unsigned seed) {
    auto mask = openvdb::MaskGrid::create(false);
    auto acc = mask->getAccessor();
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> far(-60, 60), near(-3, 10);
    for (int i = 0; i < 300; ++i) acc.setValueOn(openvdb::Coord(far(rng), far(rng), far(rng)));
    for (int i = 0; i < 300; ++i) acc.setValueOn(openvdb::Coord(near(rng), near(rng), near(rng)));
    for (int c : {-1, 0, 7, 8, 15, 16}) acc.setValueOn(openvdb::Coord(c, 7 - c, c));  // faces, edges, corners
    return mask;
}

void expectSameAsOpenVdb(int cube, int diamond) {
    for (unsigned seed : {1u, 2u, 3u}) {
        const auto ours = seeds(seed), theirs = seeds(seed);
        swirl::field_surface::dilateMask(*ours, cube, diamond);
        openvdb::tools::dilateActiveValues(theirs->tree(), cube, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
        openvdb::tools::dilateActiveValues(theirs->tree(), diamond, openvdb::tools::NN_FACE, openvdb::tools::IGNORE_TILES);
        EXPECT_EQ(ours->activeVoxelCount(), theirs->activeVoxelCount()) << "cube " << cube << ", diamond " << diamond;
        auto acc = ours->getConstAccessor();
        std::size_t missing = 0;
        for (auto v = theirs->cbeginValueOn(); v; ++v) missing += !acc.isValueOn(v.getCoord());
        EXPECT_EQ(missing, 0u) << "cube " << cube << ", diamond " << diamond << ", seed " << seed;
    }
}

TEST(MaskDilation, TheBandMasksStepsGiveOpenVdbsVoxels) { expectSameAsOpenVdb(2, 4); }

TEST(MaskDilation, OtherStepCountsGiveOpenVdbsVoxelsToo) {
    expectSameAsOpenVdb(0, 1);
    expectSameAsOpenVdb(1, 0);
    expectSameAsOpenVdb(3, 3);
    expectSameAsOpenVdb(4, 5);  // 9 voxels: beyond one leaf, OpenVDB's own steps
}

}  // namespace
