// Logical operations against voxel-by-voxel truth tables, on masks whose rows end inside a word.
#include <gtest/gtest.h>

#include <random>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/mask_test_support.h"
#include "segment/logical.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

}  // namespace

TEST(Logical, TruthTablesVoxelByVoxel) {
    for (const Dims& dims : {Dims{1, 1, 1}, Dims{63, 5, 4}, Dims{65, 7, 3}, Dims{130, 9, 11}}) {
        const Mask a = randomMask(dims, 0.5, 1), b = randomMask(dims, 0.4, 2);
        const Mask u = uniteMasks(a, b), i = intersectMasks(a, b), s = subtractMasks(a, b);
        for (int64_t z = 0; z < dims[2]; ++z)
            for (int64_t y = 0; y < dims[1]; ++y)
                for (int64_t x = 0; x < dims[0]; ++x) {
                    const bool va = a.get(x, y, z), vb = b.get(x, y, z);
                    EXPECT_EQ(u.get(x, y, z), va || vb);
                    EXPECT_EQ(i.get(x, y, z), va && vb);
                    EXPECT_EQ(s.get(x, y, z), va && !vb);
                }
        // Padding stays zero, so counts are exact.
        EXPECT_EQ(u.count() + i.count(), a.count() + b.count());
        EXPECT_EQ(s.count() + i.count(), a.count());
        Mask inPlace = a;
        combineInPlace(inPlace, b, LogicalOp::Subtract);
        EXPECT_TRUE(inPlace.sameBits(s));
    }
}

TEST(Logical, IdentitiesAndEmptyMasks) {
    const Mask a = randomMask({77, 13, 5}, 0.3, 3), zero({77, 13, 5});
    EXPECT_TRUE(uniteMasks(a, zero).sameBits(a));
    EXPECT_TRUE(intersectMasks(a, a).sameBits(a));
    EXPECT_EQ(subtractMasks(a, a).count(), 0);
    EXPECT_EQ(intersectMasks(a, zero).count(), 0);
    EXPECT_EQ(uniteMasks(Mask({0, 0, 0}), Mask({0, 0, 0})).dims(), (Dims{0, 0, 0}));
}

TEST(Logical, KeepsTheFirstGeometry) {
    Geometry g;
    g.spacing = {0.33, 0.33, 1};
    const Mask a({4, 4, 4}, g), b({4, 4, 4});
    EXPECT_EQ(uniteMasks(a, b).geometry(), g);
}

TEST(Logical, DimsMismatchNamesBoth) {
    const Mask a({10, 20, 30}), b({10, 20, 31});
    try {
        combineMasks(a, b, LogicalOp::Intersect);
        FAIL();
    } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("10x20x30"), std::string::npos) << what;
        EXPECT_NE(what.find("10x20x31"), std::string::npos) << what;
    }
    Mask c = a;
    EXPECT_THROW(combineInPlace(c, b, LogicalOp::Union), InputError);
}

TEST(Logical, NamesRoundTrip) {
    for (LogicalOp op : {LogicalOp::Union, LogicalOp::Intersect, LogicalOp::Subtract})
        EXPECT_EQ(logicalOpFromName(logicalOpName(op)), op);
    EXPECT_THROW(logicalOpFromName("xor"), InputError);
}

TEST(Logical, IndependentOfThreads) {
    const Mask a = randomMask({300, 120, 40}, 0.5, 4), b = randomMask({300, 120, 40}, 0.5, 5);
    const Mask serial = subtractMasks(a, b, false);
    ThreadLimit limit(2);
    EXPECT_TRUE(subtractMasks(a, b).sameBits(serial));
}
