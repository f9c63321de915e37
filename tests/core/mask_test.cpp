// Mask: the zero-filled constructor and Mask::uninitialised (storage without the fill) give the
// same dims, layout and errors, and a mask whose every word is written is indistinguishable from
// one built the usual way (bits, count, hash, copies).
#include <gtest/gtest.h>

#include <algorithm>

#include "atlas/core/error.h"
#include "atlas/core/mask.h"

namespace cryoatlas {
namespace {

TEST(Mask, ConstructorGivesAllFalseWithZeroPadding) {
    const Mask m({130, 3, 2});
    EXPECT_EQ(m.wordsPerRow(), 3);
    EXPECT_EQ(m.wordCount(), 3 * 3 * 2);
    EXPECT_EQ(m.count(), 0);
    EXPECT_TRUE(std::all_of(m.words(), m.words() + m.wordCount(), [](uint64_t w) { return !w; }));
}

TEST(Mask, UninitialisedHasTheSameShapeAndErrors) {
    Geometry g;
    g.spacing = {0.33, 0.33, 1.0};
    const Mask a({130, 3, 2}, g);
    const Mask b = Mask::uninitialised({130, 3, 2}, g);
    EXPECT_EQ(b.dims(), a.dims());
    EXPECT_EQ(b.wordsPerRow(), a.wordsPerRow());
    EXPECT_EQ(b.wordCount(), a.wordCount());
    EXPECT_EQ(b.geometry(), g);
    EXPECT_EQ(Mask::uninitialised({0, 5, 5}).wordCount(), 0);
    EXPECT_THROW(Mask::uninitialised({-1, 2, 2}), UsageError);
    EXPECT_THROW(Mask::uninitialised({int64_t(1) << 21, int64_t(1) << 21, 2}), UsageError);
}

TEST(Mask, UninitialisedOnceWrittenEqualsTheUsualMask) {
    const Dims dims{130, 7, 3};
    Mask usual(dims);
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x)
                if ((x * 7 + y * 3 + z) % 5 == 0) usual.set(x, y, z, true);
    Mask written = Mask::uninitialised(dims);
    std::copy(usual.words(), usual.words() + usual.wordCount(), written.words());
    EXPECT_TRUE(written.sameBits(usual));
    EXPECT_EQ(written.count(), usual.count());
    EXPECT_EQ(hashMask(written), hashMask(usual));
    const Mask copy = written;
    EXPECT_TRUE(copy.sameBits(usual));
    Mask assigned;
    assigned = written;
    EXPECT_TRUE(assigned.sameBits(usual));
    EXPECT_EQ(assigned.toBytes().data()[0], 1);
}

}  // namespace
}  // namespace cryoatlas
