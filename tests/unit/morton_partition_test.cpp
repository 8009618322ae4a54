// The Morton partition (distributed/morton_partition.h): cuts of near-equal weight, one owner per cell.
#include "distributed/morton_partition.h"

#include <gtest/gtest.h>

#include <numeric>

using namespace swirl;

TEST(MortonPartition, KeysInterleaveTheAxesAndKeepTheirOrder) {
    EXPECT_EQ(cellMortonKey({1, 0, 0}), 1u);
    EXPECT_EQ(cellMortonKey({0, 1, 0}), 2u);
    EXPECT_EQ(cellMortonKey({0, 0, 1}), 4u);
    EXPECT_EQ(cellMortonKey({3, 3, 3}), 63u);
    // 21 bits per axis: the largest cell is the largest key, no wrap-around.
    const int top = (1 << 21) - 1;
    EXPECT_EQ(cellMortonKey({top, top, top}), (1ULL << 63) - 1);
    EXPECT_LT(cellMortonKey({1023, 1023, 1023}), cellMortonKey({1024, 0, 0}));
}

TEST(MortonPartition, EqualCellsSplitIntoEqualShares) {
    std::vector<CellWeight> cells;
    for (std::uint64_t k = 0; k < 1000; ++k) cells.push_back({3 * k + 7, 1.0});
    for (int ranks : {1, 2, 3, 4, 7}) {
        const MortonPartition p = MortonPartition::balanced(cells, ranks);
        ASSERT_EQ(p.ranks(), ranks);
        // Whole cells: each share is within one cell of 1000 / ranks.
        EXPECT_LE(p.imbalance(cells), 1.0 + double(ranks) / 1000.0 + 1e-12) << ranks << " ranks";
    }
}

TEST(MortonPartition, EveryKeyHasExactlyOneOwnerInRankOrder) {
    std::vector<CellWeight> cells;
    for (std::uint64_t k = 0; k < 64; ++k) cells.push_back({k * k, double(1 + k % 5)});
    const MortonPartition p = MortonPartition::balanced(cells, 5);
    int previous = 0;
    for (std::uint64_t key = 0; key < 64 * 64 + 10; ++key) {
        const int r = p.owner(key);
        ASSERT_GE(r, 0);
        ASSERT_LT(r, 5);
        ASSERT_GE(r, previous) << "owners follow the curve";
        previous = r;
    }
    EXPECT_EQ(p.owner(~0ULL), 4);
}

TEST(MortonPartition, ACellHeavierThanAShareLeavesRanksEmptyButOwned) {
    // One cell holds 90 % of the weight: it goes to one rank whole; no key is left without an owner.
    std::vector<CellWeight> cells{{10, 1}, {20, 90}, {30, 1}, {40, 8}};
    const MortonPartition p = MortonPartition::balanced(cells, 4);
    EXPECT_EQ(p.owner(0), 0);
    const int heavy = p.owner(20);
    EXPECT_NE(p.owner(10), heavy);
    EXPECT_GE(p.imbalance(cells), 3.5);  // 90 of 100 against a mean of 25: whole cells cannot do better
    EXPECT_LE(p.imbalance(cells), 3.6 + 1e-12);
}

TEST(MortonPartition, NoWeightGivesOneOwnerForEverything) {
    const MortonPartition p = MortonPartition::balanced({}, 3);
    EXPECT_EQ(p.owner(0), p.owner(123456));
    EXPECT_THROW(MortonPartition::balanced({}, 0), std::invalid_argument);
}
