// Binary median against exact expectations (boxes, whose box counts factor per axis, also at the
// clamped border; isolated voxels and pinholes; radius 0; a ball's volume) and against a naive
// per-voxel count on random masks of awkward sizes, including radii larger than the volume.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/mask_test_support.h"
#include "segment/smoothing.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

using Radius = std::array<int64_t, 3>;

int64_t clampTo(int64_t v, int64_t n) { return std::min(std::max<int64_t>(v, 0), n - 1); }

// The definition: count the box with clamped (nearest border voxel) coordinates.
Mask naiveMedian(const Mask& m, const Radius& r) {
    Mask out(m.dims(), m.geometry());
    const int64_t size = (2 * r[0] + 1) * (2 * r[1] + 1) * (2 * r[2] + 1);
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x) {
                int64_t count = 0;
                for (int64_t dz = -r[2]; dz <= r[2]; ++dz)
                    for (int64_t dy = -r[1]; dy <= r[1]; ++dy)
                        for (int64_t dx = -r[0]; dx <= r[0]; ++dx)
                            count += m.get(clampTo(x + dx, m.dim(0)), clampTo(y + dy, m.dim(1)),
                                           clampTo(z + dz, m.dim(2)));
                if (count > size / 2) out.set(x, y, z, true);
            }
    return out;
}

Mask boxMask(const Dims& dims, const Dims& lo, const Dims& hi) {
    Mask m(dims);
    for (int64_t z = lo[2]; z < hi[2]; ++z)
        for (int64_t y = lo[1]; y < hi[1]; ++y)
            for (int64_t x = lo[0]; x < hi[0]; ++x) m.set(x, y, z, true);
    return m;
}

// The median of a box, analytically: the box count of a voxel is the product over the axes of
// the number of offsets d in [-r, r] with clamp(p + d) inside the box's interval.
Mask boxMedian(const Dims& dims, const Dims& lo, const Dims& hi, const Radius& r) {
    Mask out(dims);
    const int64_t size = (2 * r[0] + 1) * (2 * r[1] + 1) * (2 * r[2] + 1);
    auto along = [&](int a, int64_t p) {
        int64_t n = 0;
        for (int64_t d = -r[size_t(a)]; d <= r[size_t(a)]; ++d) {
            const int64_t q = clampTo(p + d, dims[size_t(a)]);
            n += q >= lo[size_t(a)] && q < hi[size_t(a)];
        }
        return n;
    };
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x)
                if (along(0, x) * along(1, y) * along(2, z) > size / 2) out.set(x, y, z, true);
    return out;
}

// {130, 100, 5}: slices of 300 words, more than one strip of the z sums.
const Dims kAwkward[] = {{67, 13, 9}, {13, 67, 9}, {9, 13, 67}, {64, 5, 7},   {130, 3, 4},
                         {1, 1, 1},   {2, 1, 3},   {128, 2, 2}, {130, 100, 5}};

}  // namespace

TEST(Median, RadiusZeroIsTheIdentity) {
    Geometry g;
    g.spacing = {0.3, 0.4, 1.5};
    Mask m = randomMask({67, 13, 9}, 0.4, 1);
    m.geometry() = g;
    const Mask out = medianMask(m, {0, 0, 0});
    EXPECT_TRUE(out.sameBits(m));
    EXPECT_EQ(out.geometry(), g);
    EXPECT_EQ(medianMask(m, {1, 0, 2}).geometry(), g);
}

TEST(Median, RemovesIsolatedVoxelsAndFillsPinholes) {
    const Dims d{70, 33, 20};
    Mask sparse(d), solid(d);
    for (int64_t i = 0; i < solid.wordCount(); ++i) solid.words()[i] = ~uint64_t(0);
    solid.clearPadding();
    Mask pierced = solid;
    // Jittered on a lattice of step 10, at least 3 voxels from the border: no box below holds
    // two of them, nor reaches past the border from one.
    std::mt19937_64 rng(5);
    for (int64_t k = 0; k < 2; ++k)
        for (int64_t j = 0; j < 3; ++j)
            for (int64_t i = 0; i < 7; ++i) {
                const int64_t x = 4 + 10 * i + int64_t(rng() % 3);
                const int64_t y = 4 + 10 * j + int64_t(rng() % 3);
                const int64_t z = 4 + 10 * k + int64_t(rng() % 3);
                sparse.set(x, y, z, true);
                pierced.set(x, y, z, false);
            }
    ASSERT_EQ(sparse.count(), 42);
    for (const Radius& r : {Radius{1, 1, 1}, Radius{2, 1, 1}, Radius{1, 0, 0}, Radius{0, 3, 2}}) {
        EXPECT_EQ(medianMask(sparse, r).count(), 0);
        EXPECT_TRUE(medianMask(pierced, r).sameBits(solid));
    }
}

TEST(Median, BoxesMatchTheFactoredCount) {
    const Dims d{70, 40, 30};
    struct Case {
        Dims lo, hi;
    };
    const Case cases[] = {
        {{10, 8, 5}, {50, 30, 25}},  // inside: the median rounds off its edges
        {{0, 0, 0}, {40, 20, 10}},   // touching three border faces (clamped: they stay)
        {{3, 0, 4}, {70, 40, 7}},    // thin slab reaching two borders
        {{20, 10, 10}, {22, 30, 20}},
    };
    for (const Case& c : cases)
        for (const Radius& r : {Radius{1, 1, 1}, Radius{2, 2, 2}, Radius{1, 2, 3}, Radius{3, 0, 1},
                                Radius{65, 1, 1}}) {
            const Mask out = medianMask(boxMask(d, c.lo, c.hi), r);
            EXPECT_TRUE(out.sameBits(boxMedian(d, c.lo, c.hi, r)))
                << formatDims(c.lo) << " - " << formatDims(c.hi) << " r " << r[0] << "," << r[1]
                << "," << r[2];
        }
}

TEST(Median, BallKeepsItsVolume) {
    // A digital ball of radius 20 voxels: the median trims a few voxels off its surface, where
    // the box straddles it, and adds almost none: 0.16% of the volume is lost at radius 1 and
    // 1.6% at radius 2 (a box of half width r over a sphere of radius R loses about r^2 / R^2).
    const Dims d{64, 64, 64};
    Mask m(d);
    paintSphere(m, {31.5, 32, 31.7}, 20);
    const double v = double(m.count());
    const double v1 = double(medianMask(m, {1, 1, 1}).count());
    const double v2 = double(medianMask(m, {2, 2, 2}).count());
    EXPECT_NEAR(v1 / v, 1.0, 0.005) << v << " " << v1;
    EXPECT_NEAR(v2 / v, 1.0, 0.025) << v << " " << v2;
}

TEST(Median, MatchesNaiveCountOnRandomMasks) {
    uint64_t seed = 1;
    for (const Dims& d : kAwkward)
        for (double density : {0.3, 0.5, 0.7})
            for (const Radius& r : {Radius{1, 1, 1}, Radius{2, 1, 0}, Radius{0, 0, 3},
                                    Radius{3, 2, 1}, Radius{70, 1, 1}, Radius{1, 5, 9}}) {
                const Mask m = randomMask(d, density, seed++);
                EXPECT_TRUE(medianMask(m, r).sameBits(naiveMedian(m, r)))
                    << formatDims(d) << " density " << density << " r " << r[0] << "," << r[1]
                    << "," << r[2];
            }
}

TEST(Median, IndependentOfThreads) {
    const Mask m = randomMask({131, 70, 45}, 0.5, 9);
    ThreadLimit limit(2);
    for (const Radius& r : {Radius{1, 1, 1}, Radius{2, 2, 2}, Radius{1, 3, 2}}) {
        const Mask a = medianMask(m, r, true);
        EXPECT_EQ(hashMask(a), hashMask(medianMask(m, r, false)));
    }
}

TEST(Median, BadRadiusThrows) {
    const Mask m({8, 8, 8});
    EXPECT_THROW(medianMask(m, {-1, 1, 1}), InputError);
    EXPECT_THROW(medianMask(m, {1, 1, -2}), InputError);
    EXPECT_THROW(medianMask(m, {1, 1 << 20, 1}), InputError);
    try {
        medianMask(m, {0, -3, 0});
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("-3"), std::string::npos) << e.what();
    }
}

TEST(MedianRadius, VoxelsAndMillimetres) {
    const glm::dvec3 s(0.5, 0.33, 2.0);
    EXPECT_EQ(medianRadius(2, RadiusUnit::Voxels, s), (Radius{2, 2, 2}));
    EXPECT_EQ(medianRadius(0, RadiusUnit::Voxels, s), (Radius{0, 0, 0}));
    EXPECT_EQ(medianRadius(1.0, RadiusUnit::Millimetres, s), (Radius{2, 3, 0}));
    // 0.99 / 0.33 is 2.9999999999999996 in doubles: the 1e-9 tolerance keeps the third voxel.
    EXPECT_EQ(medianRadius(0.99, RadiusUnit::Millimetres, s), (Radius{1, 3, 0}));
    EXPECT_EQ(medianRadius(4.0, RadiusUnit::Millimetres, s), (Radius{8, 12, 2}));
    EXPECT_THROW(medianRadius(-1, RadiusUnit::Voxels, s), InputError);
    EXPECT_THROW(medianRadius(1.5, RadiusUnit::Voxels, s), InputError);
    EXPECT_THROW(medianRadius(std::nan(""), RadiusUnit::Voxels, s), InputError);
    EXPECT_THROW(medianRadius(INFINITY, RadiusUnit::Millimetres, s), InputError);
    EXPECT_THROW(medianRadius(-0.5, RadiusUnit::Millimetres, s), InputError);
    EXPECT_THROW(medianRadius(1.0, RadiusUnit::Millimetres, {0.5, 0.0, 1.0}), InputError);
    EXPECT_THROW(medianRadius(1.0, RadiusUnit::Millimetres, {0.5, NAN, 1.0}), InputError);
    EXPECT_THROW(medianRadius(1e12, RadiusUnit::Millimetres, s), InputError);
}
