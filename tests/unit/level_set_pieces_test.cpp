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

#include <map>
#include <random>
#include <vector>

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

// The band's rule, written out: outwards from the inside's voxels, one face step per pass, each active voxel reached
// takes the label of its labelled face neighbour with the least |φ| (the first of −x, +x, −y, +y, −z, +z on a tie),
// a pass reading only the labels of the passes before it. Over the leaves' voxels; the inside's labels are
// LevelSetPieces' own (pieceAt).
std::map<openvdb::Coord, std::uint32_t> bandLabelsByTheRule(const openvdb::FloatGrid& grid, const LevelSetPieces& pieces) {
    std::map<openvdb::Coord, std::uint32_t> label;
    std::vector<openvdb::Coord> pending;
    for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf)
        for (openvdb::Index i = 0; i < leaf->SIZE; ++i) {
            const openvdb::Coord ijk = leaf->offsetToGlobalCoord(i);
            if (leaf->getValue(i) < 0) label[ijk] = pieces.pieceAt(ijk);
            else if (leaf->isValueOn(i)) pending.push_back(ijk);
        }
    const auto acc = grid.getConstAccessor();
    const openvdb::Coord steps[6] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
    for (bool any = true; any;) {
        std::vector<std::pair<openvdb::Coord, std::uint32_t>> found;
        std::vector<openvdb::Coord> left;
        for (const openvdb::Coord& ijk : pending) {
            float closest = std::numeric_limits<float>::max();
            std::uint32_t best = LevelSetPieces::kNone;
            for (const openvdb::Coord& s : steps) {
                const auto it = label.find(ijk + s);
                if (it == label.end() || !acc.probeConstLeaf(ijk + s)) continue;
                const float a = std::abs(acc.getValue(ijk + s));
                if (a < closest) closest = a, best = it->second;
            }
            if (best != LevelSetPieces::kNone) found.push_back({ijk, best});
            else left.push_back(ijk);
        }
        for (const auto& [ijk, l] : found) label[ijk] = l;
        pending.swap(left);
        any = !found.empty();
    }
    return label;
}

TEST(LevelSetPieces, BandVoxelsTakeTheLabelOfTheirNeighbourNearestTheSurfaceStepByStep) {
    // Small balls 2–7 voxels apart, so that their bands meet and the band's voxels choose between pieces (the
    // balls' symmetry gives exact ties too).
    auto grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(0.04f, openvdb::Vec3f(0, 0, 0), kVoxel, kHalfWidth);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> radius(0.015f, 0.05f), gap(0.02f, 0.07f), jitter(-0.02f, 0.02f);
    openvdb::Vec3f at(0, 0, 0);
    for (int i = 0; i < 24; ++i) {
        const float r = radius(rng);
        at += openvdb::Vec3f(gap(rng) + 2 * r, jitter(rng), jitter(rng));
        if (i % 6 == 5) at = openvdb::Vec3f(jitter(rng), at.y() + 0.12f, at.z() + jitter(rng));
        auto ball = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(r, at, kVoxel, kHalfWidth);
        openvdb::tools::csgUnion(*grid, *ball);
    }
    const LevelSetPieces pieces(*grid);
    ASSERT_GT(pieces.count(), 15u);
    const auto expected = bandLabelsByTheRule(*grid, pieces);
    std::size_t band = 0, differ = 0, between = 0;
    for (auto v = grid->cbeginValueOn(); v; ++v) {
        if (*v < 0) continue;
        const auto it = expected.find(v.getCoord());
        const std::uint32_t want = it == expected.end() ? LevelSetPieces::kNone : it->second;
        differ += pieces.pieceAt(v.getCoord()) != want;
        ++band;
        // Voxels with neighbours of two pieces at hand: where the rule's choice matters.
        std::uint32_t seen = LevelSetPieces::kNone;
        bool two = false;
        for (const openvdb::Coord& s : {openvdb::Coord(-1, 0, 0), openvdb::Coord(1, 0, 0), openvdb::Coord(0, -1, 0),
                                        openvdb::Coord(0, 1, 0), openvdb::Coord(0, 0, -1), openvdb::Coord(0, 0, 1)}) {
            const auto n = expected.find(v.getCoord() + s);
            if (n == expected.end()) continue;
            if (seen != LevelSetPieces::kNone && n->second != seen) two = true;
            seen = n->second;
        }
        between += two;
    }
    EXPECT_EQ(differ, 0u) << "of " << band << " band voxels";
    EXPECT_GT(between, 100u);  // the bands meet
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
