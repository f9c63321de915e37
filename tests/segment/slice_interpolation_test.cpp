// Fill between slices: a ball and a cone rebuilt from every 5th slice (Dice against the whole
// shape), concentric disks in mm on an anisotropic grid (the lerp of two disks' signed distances
// is the disk of the lerped radius), the same result along x, y and z for permuted inputs, key
// slices kept bit for bit, the documented limit (disks that do not overlap shrink away),
// determinism and bad input.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>

#include "atlas/core/error.h"
#include "segment/slice_interpolation.h"
#include "segment/slice_plane.h"
#include "support/mask_support.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

double dice(const Mask& a, const Mask& b) {
    int64_t both = 0;
    for (int64_t i = 0; i < a.wordCount(); ++i) both += std::popcount(a.words()[i] & b.words()[i]);
    return 2.0 * double(both) / double(a.count() + b.count());
}

// Keeps the slices along `axis` whose index i has (i - first) % step == 0.
Mask keepEvery(const Mask& m, int axis, int64_t first, int64_t step) {
    Mask out(m.dims(), m.geometry());
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x) {
                const int64_t i = std::array<int64_t, 3>{x, y, z}[size_t(axis)];
                if (i >= first && (i - first) % step == 0 && m.get(x, y, z)) out.set(x, y, z, true);
            }
    return out;
}

// Voxel (x, y, z) of `m` goes to the position that puts slices of axis 2 onto slices of `axis`
// with the same in-plane (u, v): axis 0 -> (z, x, y), axis 1 -> (x, z, y). Spacing follows.
Mask permuteFromZ(const Mask& m, int axis) {
    const Dims d = m.dims();
    const glm::dvec3 s = m.geometry().spacing;
    Geometry g;
    Dims nd = d;
    if (axis == 0) {
        nd = {d[2], d[0], d[1]};
        g.spacing = {s.z, s.x, s.y};
    } else if (axis == 1) {
        nd = {d[0], d[2], d[1]};
        g.spacing = {s.x, s.z, s.y};
    }
    Mask out(nd, g);
    for (int64_t z = 0; z < d[2]; ++z)
        for (int64_t y = 0; y < d[1]; ++y)
            for (int64_t x = 0; x < d[0]; ++x)
                if (m.get(x, y, z)) {
                    if (axis == 0)
                        out.set(z, x, y, true);
                    else if (axis == 1)
                        out.set(x, z, y, true);
                    else
                        out.set(x, y, z, true);
                }
    return out;
}

Mask ball(const Dims& dims, const glm::dvec3& centre, double r) {
    Mask m(dims);
    test::paintSphere(m, centre, r);
    return m;
}

}  // namespace

TEST(SliceInterpolation, BallFromEveryFifthSlice) {
    const Mask whole = ball({64, 64, 64}, {31.6, 32.3, 32.0}, 20.2);  // z from 12 to 52
    const Mask keys = keepEvery(whole, 2, 12, 5);
    const Mask filled = interpolateSlices(keys, 2);
    EXPECT_GE(dice(filled, whole), 0.97) << filled.count() << " vs " << whole.count();
    RecordProperty("dice", std::to_string(dice(filled, whole)));
    EXPECT_EQ(filled.geometry(), keys.geometry());
}

TEST(SliceInterpolation, ConeFromEveryFifthSlice) {
    // Apex at z = 10, base of radius 20 at z = 50: the radius is linear in z, which the
    // signed-distance lerp follows closely.
    Mask whole({64, 64, 64});
    for (int64_t z = 10; z <= 50; ++z)
        for (int64_t y = 0; y < 64; ++y)
            for (int64_t x = 0; x < 64; ++x)
                if (std::hypot(double(x) - 32.4, double(y) - 31.7) <= 20.0 * double(z - 10) / 40.0)
                    whole.set(x, y, z, true);
    const Mask filled = interpolateSlices(keepEvery(whole, 2, 10, 5), 2);
    EXPECT_GE(dice(filled, whole), 0.95) << filled.count() << " vs " << whole.count();
    RecordProperty("dice", std::to_string(dice(filled, whole)));
}

TEST(SliceInterpolation, BallAlongXAndY) {
    // x from 9 to 49 and y from 10 to 50: both poles are key slices.
    const Mask whole = ball({60, 62, 58}, {29.0, 30.0, 28.6}, 20.2);
    for (int axis = 0; axis < 2; ++axis) {
        const int64_t lo = axis == 0 ? 9 : 10;
        const Mask filled = interpolateSlices(keepEvery(whole, axis, lo, 5), axis);
        EXPECT_GE(dice(filled, whole), 0.97) << "axis " << axis;
        RecordProperty("dice_axis" + std::to_string(axis), std::to_string(dice(filled, whole)));
    }
}

TEST(SliceInterpolation, AxesAgreeOnPermutedInput) {
    // The same slices laid out along x, y or z give the same result, bit for bit: the three
    // code paths (whole rows for y and z, word bits for x) follow one rule.
    Mask shape({70, 45, 31}, Geometry{{0.6, 0.9, 2.0}});
    test::paintSphere(shape, {30.2, 20.7, 15.1}, 14.5);
    Mask keys = keepEvery(shape, 2, 3, 6);
    for (int64_t y = 0; y < 45; ++y)  // an extra off-centre blob on one key only
        for (int64_t x = 50; x < 66; ++x)
            if (std::hypot(double(x) - 58, double(y) - 30) < 7) keys.set(x, y, 9, true);
    const Mask alongZ = interpolateSlices(keys, 2);
    for (int axis = 0; axis < 2; ++axis) {
        const Mask permuted = permuteFromZ(keys, axis);
        const Mask along = interpolateSlices(permuted, axis);
        EXPECT_TRUE(along.sameBits(permuteFromZ(alongZ, axis))) << "axis " << axis;
    }
}

TEST(SliceInterpolation, ConcentricDisksInMillimetres) {
    // Disks of 6 mm and 14 mm on slices 0 and 8 of a 0.4 x 1.0 mm in-plane grid. The lerp of two
    // concentric disks' signed distances is the disk of the lerped radius; the discrete maps are
    // within a voxel of that, so every voxel farther than 1 mm from the expected circle matches.
    const Geometry g{{0.4, 1.0, 2.5}};
    const glm::dvec2 c{40.3, 20.6};  // voxels
    Mask keys({84, 42, 9}, g);
    auto mm = [&](int64_t x, int64_t y) {
        return std::hypot((double(x) - c.x) * 0.4, (double(y) - c.y) * 1.0);
    };
    for (int64_t y = 0; y < 42; ++y)
        for (int64_t x = 0; x < 84; ++x) {
            if (mm(x, y) <= 6.0) keys.set(x, y, 0, true);
            if (mm(x, y) <= 14.0) keys.set(x, y, 8, true);
        }
    const Mask filled = interpolateSlices(keys, 2);
    for (int64_t z = 1; z < 8; ++z) {
        const double r = 6.0 + (14.0 - 6.0) * double(z) / 8.0;
        int64_t wrong = 0;
        for (int64_t y = 0; y < 42; ++y)
            for (int64_t x = 0; x < 84; ++x) {
                const double d = mm(x, y);
                if (std::abs(d - r) > 1.0 && filled.get(x, y, z) != (d < r)) ++wrong;
            }
        EXPECT_EQ(wrong, 0) << "slice " << z << ", radius " << r;
    }
}

TEST(SliceInterpolation, KeySlicesAreKeptAndTheRestOutsideIsEmpty) {
    // Random noise on a few key slices (many one-voxel components, the worst case for a
    // distance map's sign): the key slices come back bit for bit along every axis, and slices
    // outside the first and last key stay empty.
    const Geometry g{{0.3, 0.7, 2.0}};
    for (int axis = 0; axis < 3; ++axis) {
        const Dims dims{70, 40, 30};
        const Mask noise = test::randomMask(dims, 0.35, 11 + uint64_t(axis));
        Mask keys(dims, g);
        const std::vector<int64_t> keyIndex{3, 9, 10, 17};
        for (int64_t z = 0; z < dims[2]; ++z)
            for (int64_t y = 0; y < dims[1]; ++y)
                for (int64_t x = 0; x < dims[0]; ++x) {
                    const int64_t i = std::array<int64_t, 3>{x, y, z}[size_t(axis)];
                    if (std::find(keyIndex.begin(), keyIndex.end(), i) != keyIndex.end() &&
                        noise.get(x, y, z))
                        keys.set(x, y, z, true);
                }
        const Mask filled = interpolateSlices(keys, axis);
        for (int64_t k = 0; k < dims[size_t(axis)]; ++k) {
            const Mask got = extractSlice(filled, {axis, k});
            if (std::find(keyIndex.begin(), keyIndex.end(), k) != keyIndex.end())
                EXPECT_TRUE(got.sameBits(extractSlice(keys, {axis, k}))) << axis << " " << k;
            else if (k < 3 || k > 17)
                EXPECT_EQ(got.count(), 0) << axis << " " << k;
            else
                EXPECT_GT(got.count(), 0) << axis << " " << k;
        }
    }
}

TEST(SliceInterpolation, SingleKeySliceGivesJustThatSlice) {
    for (int axis = 0; axis < 3; ++axis) {
        Mask keys({50, 40, 30});
        const glm::dvec3 c{25.5, 20.2, 14.8};
        for (int64_t a = 0; a < 40; ++a)
            for (int64_t b = 0; b < 40; ++b) {
                std::array<int64_t, 3> v{};
                v[size_t(axis)] = 12;
                const std::array<int, 2> p = planeAxes(axis);
                v[size_t(p[0])] = a;
                v[size_t(p[1])] = b;
                if (keys.contains(v[0], v[1], v[2]) &&
                    std::hypot(double(a) - c[p[0]], double(b) - c[p[1]]) < 9.0)
                    keys.set(v[0], v[1], v[2], true);
            }
        ASSERT_GT(keys.count(), 0);
        EXPECT_TRUE(interpolateSlices(keys, axis).sameBits(keys)) << "axis " << axis;
    }
    // A completely full key slice (no unset voxel: the inside distance is the slice diagonal).
    Mask full({20, 10, 5});
    for (int64_t y = 0; y < 10; ++y)
        for (int64_t x = 0; x < 20; ++x) {
            full.set(x, y, 0, true);
            if (std::hypot(double(x) - 10, double(y) - 5) < 3) full.set(x, y, 4, true);
        }
    const Mask filled = interpolateSlices(full, 2);
    EXPECT_TRUE(extractSlice(filled, {2, 0}).sameBits(extractSlice(full, {2, 0})));
    for (int64_t z = 1; z < 4; ++z) {  // shrinking towards the small disk, nested
        EXPECT_GE(extractSlice(filled, {2, z}).count(), extractSlice(filled, {2, z + 1}).count());
        for (int64_t y = 0; y < 10; ++y)
            for (int64_t x = 0; x < 20; ++x)
                if (filled.get(x, y, z + 1)) {
                    EXPECT_TRUE(filled.get(x, y, z)) << x << "," << y;
                }
    }
    EXPECT_LT(extractSlice(filled, {2, 3}).count(), 200);
    EXPECT_GT(extractSlice(filled, {2, 3}).count(), extractSlice(full, {2, 4}).count());
}

TEST(SliceInterpolation, DisksThatDoNotOverlapShrinkAway) {
    // The documented limit of signed-distance interpolation: nothing is matched or moved.
    Mask keys({64, 64, 11});
    for (int64_t y = 0; y < 64; ++y)
        for (int64_t x = 0; x < 64; ++x) {
            if (std::hypot(double(x) - 15, double(y) - 32) <= 6) keys.set(x, y, 0, true);
            if (std::hypot(double(x) - 49, double(y) - 32) <= 6) keys.set(x, y, 10, true);
        }
    const Mask filled = interpolateSlices(keys, 2);
    EXPECT_TRUE(filled.get(15, 32, 1));
    EXPECT_TRUE(filled.get(49, 32, 9));
    EXPECT_EQ(extractSlice(filled, {2, 5}).count(), 0);
    EXPECT_FALSE(filled.get(32, 32, 5));
}

TEST(SliceInterpolation, DeterministicAcrossThreads) {
    Mask shape({130, 70, 60}, Geometry{{0.5, 0.8, 1.5}});
    test::paintSphere(shape, {60.4, 33.3, 29.1}, 27.0);
    test::paintSphere(shape, {100.2, 40.1, 20.5}, 12.0);
    for (int axis = 0; axis < 3; ++axis) {
        const int64_t lo = std::array<int64_t, 3>{2, 4, 2}[size_t(axis)];
        const Mask keys = keepEvery(shape, axis, lo, 7);
        const Mask a = interpolateSlices(keys, axis, true);
        const Mask b = interpolateSlices(keys, axis, false);
        EXPECT_EQ(hashMask(a), hashMask(b)) << "axis " << axis;
        EXPECT_GT(a.count(), keys.count());
    }
}

TEST(SliceInterpolation, EmptyAndBadInput) {
    EXPECT_EQ(interpolateSlices(Mask({10, 10, 10}), 2).count(), 0);
    EXPECT_EQ(interpolateSlices(Mask({0, 10, 10}), 0).count(), 0);
    EXPECT_THROW(interpolateSlices(Mask({4, 4, 4}), 3), InputError);
    EXPECT_THROW(interpolateSlices(Mask({4, 4, 4}), -1), InputError);
    try {
        interpolateSlices(Mask({4, 4, 4}, Geometry{{1.0, NAN, 1.0}}), 2);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("spacing"), std::string::npos) << e.what();
    }
    EXPECT_THROW(interpolateSlices(Mask({4, 4, 4}, Geometry{{0.0, 1.0, 1.0}}), 1), InputError);
    // The spacing along the interpolation axis does not enter the in-plane distances.
    EXPECT_NO_THROW(interpolateSlices(Mask({4, 4, 4}, Geometry{{1.0, 1.0, 1.0}}), 2));
}
