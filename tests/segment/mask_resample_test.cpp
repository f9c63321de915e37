// Mask resampling by nearest neighbour through world coordinates: the same grid is a copy, half
// the spacing gives 2x2x2 blocks (with the tie rule when centres fall halfway), double the
// spacing picks every other voxel, translations shift, an oblique target matches a per-voxel
// reference, points outside the source are unset, and threads do not matter.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "atlas/core/error.h"
#include "segment/mask_resample.h"
#include "support/mask_support.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

Mask withGeometry(Mask m, const Geometry& g) {
    m.geometry() = g;
    return m;
}

// A shared registration (rotation and translation) that both grids go through.
glm::dmat4 registration() {
    glm::dmat4 r = glm::translate(glm::dmat4(1.0), glm::dvec3(12.5, -40.0, 7.25));
    return glm::rotate(r, 0.6, glm::normalize(glm::dvec3(1, -1, 2)));
}

}  // namespace

TEST(MaskResample, SameGrid) {
    Geometry a;
    a.spacing = {0.33, 0.33, 1.0};
    a.origin = {10, 20, 30};
    Geometry b = a;
    EXPECT_TRUE(sameGrid({4, 5, 6}, a, {4, 5, 6}, b));
    EXPECT_FALSE(sameGrid({4, 5, 6}, a, {4, 5, 7}, b));
    b.origin.x += 1e-10;
    EXPECT_TRUE(sameGrid({4, 5, 6}, a, {4, 5, 6}, b));
    b.origin.x += 1e-6;
    EXPECT_FALSE(sameGrid({4, 5, 6}, a, {4, 5, 6}, b));
    b = a;
    b.registration = registration();
    EXPECT_FALSE(sameGrid({4, 5, 6}, a, {4, 5, 6}, b));
}

TEST(MaskResample, SameGridIsACopyWithTheNewGeometry) {
    Geometry g;
    g.spacing = {0.7, 0.4, 1.1};
    g.registration = registration();
    const Mask m = withGeometry(test::randomMask({70, 9, 8}, 0.4, 3), g);
    Geometry h = g;
    h.origin.z += 1e-11;
    const Mask out = resampleMask(m, m.dims(), h);
    EXPECT_TRUE(out.sameBits(m));
    EXPECT_EQ(out.geometry(), h);
}

TEST(MaskResample, HalfTheSpacingGivesBlocks) {
    for (const bool registered : {false, true}) {
        Geometry src;
        src.spacing = {1.0, 0.6, 1.5};
        src.origin = {3.0, -2.0, 5.0};
        if (registered) src.registration = registration();
        const Mask m = withGeometry(test::randomMask({11, 8, 6}, 0.5, 7), src);
        // Target centres a quarter of a source voxel off the source centres: no ties, so source
        // voxel i covers target voxels 2i and 2i + 1 on each axis.
        Geometry dst = src;
        dst.spacing = src.spacing * 0.5;
        dst.origin = src.origin - 0.25 * src.spacing;
        const Mask up = resampleMask(m, {22, 16, 12}, dst);
        EXPECT_EQ(up.geometry(), dst);
        EXPECT_EQ(up.count(), 8 * m.count()) << "registered " << registered;
        for (int64_t z = 0; z < 12; ++z)
            for (int64_t y = 0; y < 16; ++y)
                for (int64_t x = 0; x < 22; ++x)
                    ASSERT_EQ(up.get(x, y, z), m.get(x / 2, y / 2, z / 2))
                        << x << "," << y << "," << z;
    }
}

TEST(MaskResample, TiesRoundHalfAwayFromZero) {
    // The same origin and half the spacing: odd target centres fall exactly halfway and go to
    // the higher source index, so source i covers target 2i - 1 and 2i; target 2n - 1 rounds to
    // n, outside the source.
    Geometry src;
    const Mask m = withGeometry(test::randomMask({9, 7, 5}, 0.5, 9), src);
    Geometry dst;
    dst.spacing = {0.5, 0.5, 0.5};
    const Mask up = resampleMask(m, {18, 14, 10}, dst);
    auto source = [](int64_t t) { return (t + 1) / 2; };
    for (int64_t z = 0; z < 10; ++z)
        for (int64_t y = 0; y < 14; ++y)
            for (int64_t x = 0; x < 18; ++x) {
                const bool inside = source(x) < 9 && source(y) < 7 && source(z) < 5;
                ASSERT_EQ(up.get(x, y, z), inside && m.get(source(x), source(y), source(z)))
                    << x << "," << y << "," << z;
            }
}

TEST(MaskResample, DoubleTheSpacingPicksEveryOtherVoxel) {
    Geometry src;
    src.spacing = {0.33, 0.33, 1.0};
    const Mask m = withGeometry(test::randomMask({130, 20, 9}, 0.5, 4), src);
    Geometry dst = src;
    dst.spacing *= 2.0;
    const Mask down = resampleMask(m, {65, 10, 5}, dst);
    for (int64_t z = 0; z < 5; ++z)
        for (int64_t y = 0; y < 10; ++y)
            for (int64_t x = 0; x < 65; ++x)
                ASSERT_EQ(down.get(x, y, z), m.get(2 * x, 2 * y, 2 * z));
}

TEST(MaskResample, TranslationShiftsAndOutsideIsUnset) {
    Geometry src;
    src.spacing = {0.4, 0.7, 1.2};
    src.origin = {-100.0, 50.0, 1000.0};
    const Dims sd{70, 12, 10};
    const Mask m = withGeometry(test::randomMask(sd, 0.5, 5), src);
    // Target voxel v sits at source index v + (3.3, -2.2, 1.1): rounds to v + (3, -2, 1).
    Geometry dst = src;
    dst.origin = src.origin + glm::dvec3(3.3, -2.2, 1.1) * src.spacing;
    const Mask shifted = resampleMask(m, sd, dst);
    int64_t set = 0;
    for (int64_t z = 0; z < sd[2]; ++z)
        for (int64_t y = 0; y < sd[1]; ++y)
            for (int64_t x = 0; x < sd[0]; ++x) {
                const bool in = m.contains(x + 3, y - 2, z + 1) && m.get(x + 3, y - 2, z + 1);
                set += in;
                ASSERT_EQ(shifted.get(x, y, z), in) << x << "," << y << "," << z;
            }
    EXPECT_EQ(shifted.count(), set);
    EXPECT_EQ(shifted.row(5, 5)[1] & ~shifted.lastWordMask(), 0u);
    // A target grid wholly beyond the source is empty.
    Geometry far = src;
    far.origin.x += 1000.0;
    EXPECT_EQ(resampleMask(m, sd, far).count(), 0);
}

TEST(MaskResample, ObliqueTargetMatchesAPerVoxelReference) {
    Geometry src;
    src.spacing = {0.8, 0.8, 1.5};
    src.registration = registration();
    Mask m({40, 36, 20}, src);
    test::paintSphere(m, {19.6, 17.2, 9.7}, 9.0);
    m = withGeometry(m, src);
    Geometry dst;
    dst.spacing = {0.55, 0.6, 0.9};
    dst.direction =
        glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.7, glm::normalize(glm::dvec3(2, 1, 1))));
    dst.origin = glm::dvec3(src.registration * glm::dvec4(2.0, 1.0, 0.5, 1.0));
    const Dims dd{48, 44, 30};
    const Mask out = resampleMask(m, dd, dst);
    const glm::dmat4 t = src.voxelFromWorld() * dst.worldFromVoxel();
    int64_t mismatches = 0, set = 0;
    for (int64_t z = 0; z < dd[2]; ++z)
        for (int64_t y = 0; y < dd[1]; ++y)
            for (int64_t x = 0; x < dd[0]; ++x) {
                const glm::dvec3 s(t * glm::dvec4(double(x), double(y), double(z), 1.0));
                const glm::dvec3 r(std::round(s.x), std::round(s.y), std::round(s.z));
                const bool in = m.contains(int64_t(r.x), int64_t(r.y), int64_t(r.z)) &&
                                m.get(int64_t(r.x), int64_t(r.y), int64_t(r.z));
                set += in;
                mismatches += out.get(x, y, z) != in;
            }
    EXPECT_EQ(mismatches, 0);
    EXPECT_GT(set, 500);
    EXPECT_EQ(hashMask(resampleMask(m, dd, dst, false)), hashMask(out));
}

TEST(MaskResample, BadGeometryThrows) {
    const Mask m({4, 4, 4});
    EXPECT_THROW(resampleMask(m, {4, 4, 4}, Geometry{{0.0, 1.0, 1.0}}), InputError);
    Mask bad = withGeometry(m, Geometry{{1.0, NAN, 1.0}});
    EXPECT_THROW(resampleMask(bad, {4, 4, 4}, Geometry{}), InputError);
    EXPECT_EQ(resampleMask(m, {0, 3, 3}, Geometry{}).count(), 0);
}
