#include <gtest/gtest.h>

#include <algorithm>

#include "ingest/natural_sort.h"

namespace cryoatlas::ingest {
namespace {

TEST(NaturalSort, NumbersCompareByValue) {
    EXPECT_TRUE(naturalLess("2.png", "10.png"));
    EXPECT_FALSE(naturalLess("10.png", "2.png"));
    EXPECT_TRUE(naturalLess("slice9_b", "slice10_a"));
    EXPECT_TRUE(naturalLess("a", "b"));
    EXPECT_TRUE(naturalLess("a1", "a1b"));
    EXPECT_FALSE(naturalLess("x", "x"));
}

TEST(NaturalSort, LeadingZerosTieBreakDeterministically) {
    // Equal by value: still a strict, total order.
    EXPECT_NE(naturalLess("7.png", "007.png"), naturalLess("007.png", "7.png"));
    EXPECT_TRUE(naturalLess("007.png", "8.png"));
}

TEST(NaturalSort, SortsTheFrogNames) {
    std::vector<std::filesystem::path> p = {"d/100.png", "d/15.png", "d/2.png",
                                            "d/16.png",  "d/1.png",  "d/137.png"};
    naturalSort(p);
    std::vector<std::string> names;
    for (const auto& x : p) names.push_back(x.filename().string());
    EXPECT_EQ(names, (std::vector<std::string>{"1.png", "2.png", "15.png", "16.png", "100.png",
                                               "137.png"}));
}

TEST(NaturalSort, HugeDigitRunsDoNotOverflow) {
    EXPECT_TRUE(naturalLess("99999999999999999999999", "100000000000000000000000"));
}

}  // namespace
}  // namespace cryoatlas::ingest
