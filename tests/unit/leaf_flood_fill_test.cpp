// The trims' leaf flood fill (field_surface::floodFillLeaf, app/render/field_surface.h) gives every voxel the value
// OpenVDB's signed flood fill gives it (tools::SignedFloodFillOp on a leaf): leaves with random active voxels and
// signs, from a few active voxels to nearly all, rows whose first voxel is active or not, and a leaf with none.
#include "app/render/field_surface.h"

#include <openvdb/tools/SignedFloodFill.h>

#include <gtest/gtest.h>

#include <random>

namespace {

using Leaf = openvdb::FloatTree::LeafNodeType;

// A leaf whose voxels have random signs and values, a fraction `on` of them active.
Leaf randomLeaf(std::mt19937& rng, double on) {
    Leaf leaf(openvdb::Coord(0), 0.f, false);
    std::uniform_real_distribution<float> value(-2.f, 2.f);
    std::bernoulli_distribution active(on);
    for (openvdb::Index i = 0; i < Leaf::SIZE; ++i) {
        leaf.setValueOnly(i, value(rng));
        if (active(rng)) leaf.setValueOn(i);
    }
    return leaf;
}

TEST(LeafFloodFill, GivesEveryVoxelOpenVdbsSignedFloodFillValue) {
    const float band = 0.75f;
    openvdb::FloatTree reference(band);
    const openvdb::tools::SignedFloodFillOp<openvdb::FloatTree> openVdbs(reference);
    std::mt19937 rng(7);
    int leaves = 0;
    for (double on : {0.0, 0.002, 0.02, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 1.0})
        for (int trial = 0; trial < 40; ++trial, ++leaves) {
            Leaf ours = randomLeaf(rng, on), theirs = ours;
            swirl::field_surface::floodFillLeaf(ours, band);
            openVdbs(theirs);
            for (openvdb::Index i = 0; i < Leaf::SIZE; ++i) {
                ASSERT_EQ(ours.getValue(i), theirs.getValue(i)) << "leaf " << leaves << ", voxel " << i;
                ASSERT_EQ(ours.isValueOn(i), theirs.isValueOn(i));
            }
        }
}

}  // namespace
