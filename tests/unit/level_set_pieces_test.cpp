// LevelSetPieces (app/render/level_set_pieces.h): two separate balls of water are two pieces, whatever lies inside
// one (leaf voxels or a deep interior of tiles) belongs to it, band voxels take the piece they border, and the
// cached lookup many voxels go through (Lookup) answers exactly as pieceAt does, and the pieces' measures are
// OpenVDB's LevelSetMeasure split by piece.
#include "app/render/level_set_pieces.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/LevelSetMeasure.h>

#include <gtest/gtest.h>

namespace {

using swirl::LevelSetPieces;

const bool kVdbReady = (openvdb::initialize(), true);

constexpr float kVoxel = 0.01f;  // m
constexpr float kHalfWidth = 3;  // voxels

// A large ball (radius 60 voxels: its interior holds whole tiles of 8³ and 128³ after pruning) and a small one (5
// voxels) beside it, as one sign-filled narrow-band level set.
openvdb::FloatGrid::Ptr twoBalls() {
    auto big = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(0.6f, openvdb::Vec3f(0, 0, 0), kVoxel, kHalfWidth);
    auto small = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(0.05f, openvdb::Vec3f(0.8f, 0, 0), kVoxel, kHalfWidth);
    openvdb::tools::csgUnion(*big, *small);
    return big;
}

TEST(LevelSetPieces, SeparateBallsAreSeparatePiecesTheirInsidesIncluded) {
    auto grid = twoBalls();
    const openvdb::FloatGrid::ConstAccessor acc = grid->getConstAccessor();
    const openvdb::Coord bigCentre(0, 0, 0), bigInside(45, 0, 0), smallCentre(80, 0, 0), between(68, 0, 0);
    ASSERT_LT(acc.getValueDepth(bigCentre), 3) << "the big ball's centre should lie in a tile";
    const LevelSetPieces pieces(*grid);
    EXPECT_EQ(pieces.count(), 2u);
    const std::uint32_t big = pieces.pieceAt(bigCentre), small = pieces.pieceAt(smallCentre);
    EXPECT_NE(big, LevelSetPieces::kNone);
    EXPECT_NE(small, LevelSetPieces::kNone);
    EXPECT_NE(big, small);
    EXPECT_EQ(pieces.pieceAt(bigInside), big);
    // Between the balls, 8 voxels outside the big one and 7 outside the small one: beyond both bands.
    EXPECT_EQ(pieces.pieceAt(between), LevelSetPieces::kNone);
    // A band voxel just outside the small ball takes its piece.
    EXPECT_EQ(pieces.pieceAt(openvdb::Coord(86, 0, 0)), small);
}

TEST(LevelSetPieces, CachedLookupAnswersAsPieceAtOverEveryVoxel) {
    auto grid = twoBalls();
    const LevelSetPieces pieces(*grid);
    LevelSetPieces::Lookup lookup(pieces);
    std::size_t differ = 0, labelled = 0;
    // Rows along z first, then along x, so that the cache sees both runs within a leaf and jumps between leaves.
    for (int order = 0; order < 2; ++order)
        for (int a = -70; a <= 90; a += 3)
            for (int b = -70; b <= 70; b += 3)
                for (int c = -70; c <= 70; ++c) {
                    const openvdb::Coord ijk = order == 0 ? openvdb::Coord(a, b, c) : openvdb::Coord(c + 10, b, a - 10);
                    const std::uint32_t expected = pieces.pieceAt(ijk);
                    differ += lookup(ijk) != expected;
                    labelled += expected != LevelSetPieces::kNone;
                }
    EXPECT_EQ(differ, 0u);
    EXPECT_GT(labelled, 10000u);  // the walk crosses both pieces' insides and bands
}

}  // namespace

TEST(LevelSetPieces, EachPiecesMeasureIsOpenVdbsLevelSetMeasureOfThatPieceAlone) {
    // The per-piece measure is LevelSetMeasure's sums split by piece (the same smeared δ of half width 1.5 voxels,
    // central differences): each ball's area and volume in the two-ball grid are those OpenVDB's LevelSetMeasure
    // gives for that ball alone, to 1e-6 (LevelSetMeasure forms the gradient in float, the pieces in double:
    // 3e-8 apart here).
    const float radius[2] = {0.6f, 0.05f};
    const openvdb::Vec3f centre[2] = {{0, 0, 0}, {0.8f, 0, 0}};
    auto grid = twoBalls();
    const LevelSetPieces pieces(*grid);
    ASSERT_EQ(pieces.count(), 2u);
    const auto m = pieces.measure();
    for (int b = 0; b < 2; ++b) {
        auto alone = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(radius[b], centre[b], kVoxel, kHalfWidth);
        openvdb::tools::LevelSetMeasure<openvdb::FloatGrid> reference(*alone);
        const double area = reference.area(true), volume = reference.volume(true);
        const std::uint32_t piece = pieces.pieceAt(openvdb::Coord::round(centre[b] / kVoxel));
        ASSERT_LT(piece, 2u);
        EXPECT_NEAR(m[piece].area, area, 1e-6 * area) << "ball " << b;
        EXPECT_NEAR(m[piece].volume, volume, 1e-6 * volume) << "ball " << b;
    }
}
