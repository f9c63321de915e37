// Gaussian smoothing of masks against the definition (a full-volume float convolution written out
// naively, which must agree bit for bit whatever the tiling), exact expectations (a half-space and
// a box's faces are kept, a box cut by the border keeps its cut face, an isolated voxel goes) and
// the analytic shrinkage of a blurred sphere; tiling and threads must not change a bit.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <numbers>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/halo_tiles.h"
#include "segment/mask_test_support.h"
#include "segment/smoothing.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

Mask withSpacing(Mask m, const glm::dvec3& spacing) {
    m.geometry().spacing = spacing;
    return m;
}

Mask boxMask(const Dims& dims, const Dims& lo, const Dims& hi) {
    Mask m(dims);
    setBox(m, VoxelBox{lo, hi});
    return m;
}

// The documented kernel: radius floor(3 sigma) voxels (with the 1e-9 tolerance), weights
// exp(-i^2 / (2 sigma^2)) normalised in double over the taps in order, then rounded to float.
std::vector<float> kernel(double sigmaVoxels) {
    const int64_t r = int64_t(std::floor(3 * sigmaVoxels * (1 + 1e-9)));
    std::vector<double> e;
    double sum = 0;
    for (int64_t i = -r; i <= r; ++i) {
        const double t = double(i) / sigmaVoxels;
        e.push_back(std::exp(-0.5 * t * t));
        sum += e.back();
    }
    std::vector<float> w;
    for (double v : e) w.push_back(float(v / sum));
    return w;
}

// The definition, on full-volume float arrays: x, then y, then z, each tap by tap in order with
// clamped (nearest border voxel) coordinates; set iff >= 0.5.
Mask naiveGaussian(const Mask& m, double sigmaMm) {
    const Dims n = m.dims();
    const glm::dvec3 s = m.geometry().spacing;
    auto at = [&](int64_t x, int64_t y, int64_t z) { return (z * n[1] + y) * n[0] + x; };
    auto clampTo = [](int64_t v, int64_t size) {
        return std::min(std::max<int64_t>(v, 0), size - 1);
    };
    std::vector<float> a(size_t(voxelCount(n))), b(a.size());
    for (int64_t z = 0; z < n[2]; ++z)
        for (int64_t y = 0; y < n[1]; ++y)
            for (int64_t x = 0; x < n[0]; ++x) a[size_t(at(x, y, z))] = m.get(x, y, z) ? 1.f : 0.f;
    for (int axis = 0; axis < 3; ++axis) {
        const std::vector<float> w = kernel(sigmaMm / s[axis]);
        const int64_t r = int64_t(w.size() / 2);
        for (int64_t z = 0; z < n[2]; ++z)
            for (int64_t y = 0; y < n[1]; ++y)
                for (int64_t x = 0; x < n[0]; ++x) {
                    float acc = 0;
                    for (int64_t k = 0; k <= 2 * r; ++k) {
                        int64_t p[3] = {x, y, z};
                        p[axis] = clampTo(p[axis] - r + k, n[size_t(axis)]);
                        acc += w[size_t(k)] * a[size_t(at(p[0], p[1], p[2]))];
                    }
                    b[size_t(at(x, y, z))] = acc;
                }
        std::swap(a, b);
    }
    Mask out(n, m.geometry());
    for (int64_t z = 0; z < n[2]; ++z)
        for (int64_t y = 0; y < n[1]; ++y)
            for (int64_t x = 0; x < n[0]; ++x)
                if (a[size_t(at(x, y, z))] >= 0.5f) out.set(x, y, z, true);
    return out;
}

// A union of random balls (voxel units).
Mask blobMask(const Dims& dims, int blobs, double maxRadius, uint64_t seed) {
    Mask m(dims);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < blobs; ++i) {
        const double cx = u(rng) * double(dims[0]), cy = u(rng) * double(dims[1]),
                     cz = u(rng) * double(dims[2]), r = 1 + u(rng) * (maxRadius - 1);
        paintSphere(m, {cx, cy, cz}, r);
    }
    return m;
}

int64_t voxelsNotIn(const Mask& a, const Mask& b) {
    int64_t n = 0;
    for (int64_t i = 0; i < a.wordCount(); ++i) n += std::popcount(a.words()[i] & ~b.words()[i]);
    return n;
}

double sphereVolume(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }

}  // namespace

TEST(GaussianSmoothing, EqualsTheFullVolumeDefinitionBitForBit) {
    const Dims sizes[] = {{70, 33, 21}, {13, 40, 17}, {130, 9, 11}, {1, 5, 3}};
    const glm::dvec3 spacings[] = {{1, 1, 1}, {0.33, 0.33, 1.0}, {0.7, 1.3, 2.9}};
    for (const Dims& dims : sizes)
        for (const glm::dvec3& s : spacings) {
            const Mask masks[] = {withSpacing(randomMask(dims, 0.5, 3), s),
                                  withSpacing(blobMask(dims, 10, 7, 4), s)};
            for (const Mask& m : masks)
                for (double sigma : {0.4, 1.0, 1.7, 3.0}) {
                    const Mask expected = naiveGaussian(m, sigma);
                    EXPECT_TRUE(gaussianMask(m, sigma).sameBits(expected))
                        << formatDims(dims) << " s=" << s.x << "," << s.y << "," << s.z
                        << " sigma=" << sigma;
                    EXPECT_TRUE(
                        detail::gaussianMaskWithTiles(m, sigma, {64, 5, 3}).sameBits(expected));
                }
        }
}

TEST(GaussianSmoothing, ABallShrinksByTheCurvatureShift) {
    // The 0.5 level of a sphere of radius R blurred by a Gaussian of standard deviation sigma
    // moves inwards by sigma^2 / R, to first order (mean curvature 2 / R; the next term is
    // O(sigma^4 / R^3), here 0.005 voxel). Expected volume: 4/3 pi (R - sigma^2 / R)^3. The
    // tolerance is a quarter of the predicted loss (741 voxels here): it covers the digitisation
    // of the result (the count of a digitised sphere is off by some tens of voxels at this
    // size) and the staircase of the digitised input, which a sigma of 2 voxels smooths out;
    // a sigma under about 1.5 voxels would not.
    const double R = 15, sigma = 2;
    const Dims dims{50, 50, 50};
    Mask ball(dims);
    paintSphere(ball, {25.3, 24.8, 25.1}, R);
    const Mask smoothed = gaussianMask(ball, sigma);
    const double predicted = sphereVolume(R - sigma * sigma / R);
    const double loss = sphereVolume(R) - predicted;
    EXPECT_NEAR(double(smoothed.count()), predicted, 0.25 * loss);
    EXPECT_EQ(voxelsNotIn(smoothed, ball), 0);  // a convex body only shrinks
    EXPECT_EQ(smoothed.geometry(), ball.geometry());

    // Anisotropic: a 10 mm sphere on 0.5 x 0.5 x 1 mm voxels, sigma 1.5 mm (3, 3 and 1.5
    // voxels); in mm the shift is again sigma^2 / R.
    Mask aniso = withSpacing(Mask({60, 60, 34}), {0.5, 0.5, 1.0});
    for (int64_t z = 0; z < 34; ++z)
        for (int64_t y = 0; y < 60; ++y)
            for (int64_t x = 0; x < 60; ++x) {
                const double dx = (double(x) - 29.7) * 0.5, dy = (double(y) - 30.2) * 0.5,
                             dz = double(z) - 16.6;
                if (dx * dx + dy * dy + dz * dz <= 100) aniso.set(x, y, z, true);
            }
    const double voxel = 0.5 * 0.5 * 1.0, Ra = 10, sa = 1.5;
    const double predictedMm = sphereVolume(Ra - sa * sa / Ra);
    const double lossMm = sphereVolume(Ra) - predictedMm;
    EXPECT_NEAR(double(gaussianMask(aniso, sa).count()) * voxel, predictedMm, 0.25 * lossMm);
}

TEST(GaussianSmoothing, RemovesAnIsolatedVoxelAndKeepsABoxsInteriorAndFaces) {
    Mask one({21, 21, 21});
    one.set(10, 10, 10, true);
    EXPECT_EQ(gaussianMask(one, 1.0).count(), 0);  // its value is w0^3 = 0.064
    // A sigma whose kernel radius rounds to 0 voxels (3 sigma < 1) is the identity.
    EXPECT_TRUE(gaussianMask(one, 0.3).sameBits(one));

    // A box is separable: its smoothed value is the product of three 1-D profiles, each >= 0.5
    // inside and < 0.5 outside a face. So nothing outside the box is set, the middle of every
    // face stays, and only edges and corners round off.
    const Dims dims{70, 50, 40};
    const Mask box = boxMask(dims, {10, 8, 6}, {50, 38, 30});
    const double sigma = 1.5;
    const Mask smoothed = gaussianMask(box, sigma);
    EXPECT_EQ(voxelsNotIn(smoothed, box), 0);
    const int64_t r = int64_t(3 * sigma);  // the kernel radius
    EXPECT_EQ(
        voxelsNotIn(boxMask(dims, {10 + r, 8 + r, 6 + r}, {50 - r, 38 - r, 30 - r}), smoothed), 0);
    for (int64_t x : {10, 49}) EXPECT_TRUE(smoothed.get(x, 23, 18));
    for (int64_t y : {8, 37}) EXPECT_TRUE(smoothed.get(30, y, 18));
    for (int64_t z : {6, 29}) EXPECT_TRUE(smoothed.get(30, 23, z));
    EXPECT_FALSE(smoothed.get(10, 8, 6));  // a corner rounds off
    EXPECT_LT(smoothed.count(), box.count());

    // A half-space is a fixed point, whatever sigma (its profile does not depend on y or z).
    const Mask half = boxMask({50, 20, 20}, {0, 0, 0}, {17, 20, 20});
    for (double sg : {0.7, 2.0, 5.0}) EXPECT_TRUE(gaussianMask(half, sg).sameBits(half)) << sg;
}

TEST(GaussianSmoothing, AMaskCutByTheBorderKeepsItsCutFace) {
    // Voxels outside take the nearest border value, so a box flush with x = 0 smooths exactly as
    // the same box continued 20 voxels past the border (more than the kernel radius) would.
    const double sigma = 1.5;
    const Mask cut = boxMask({40, 30, 30}, {0, 5, 5}, {20, 25, 25});
    const Mask continued = boxMask({60, 30, 30}, {0, 5, 5}, {40, 25, 25});
    const Mask a = gaussianMask(cut, sigma), b = gaussianMask(continued, sigma);
    for (int64_t z = 0; z < 30; ++z)
        for (int64_t y = 0; y < 30; ++y)
            for (int64_t x = 0; x < 40; ++x) ASSERT_EQ(a.get(x, y, z), b.get(x + 20, y, z));
    for (int64_t y = 6; y < 24; ++y)
        for (int64_t z = 6; z < 24; ++z) EXPECT_TRUE(a.get(0, y, z));  // the cut face
    // A mask that fills the volume stays full; an empty one stays empty.
    const Mask full = boxMask({40, 30, 30}, {0, 0, 0}, {40, 30, 30});
    EXPECT_TRUE(gaussianMask(full, 2.0).sameBits(full));
    EXPECT_EQ(gaussianMask(Mask({40, 30, 30}), 2.0).count(), 0);
    EXPECT_TRUE(gaussianMask(Mask({0, 3, 3}), 2.0).empty());
}

TEST(GaussianSmoothing, ResultDoesNotDependOnThreadsOrTiles) {
    const Mask m = withSpacing(blobMask({150, 70, 45}, 30, 9, 6), {0.45, 0.6, 1.1});
    const Dims tiles[] = {{64, 3, 2}, {64, 17, 5}, {128, 64, 8}, {192, 70, 45}};
    for (double sigma : {0.5, 1.3, 4.0}) {
        const std::string expected = hashMask(gaussianMask(m, sigma, false));
        {
            ThreadLimit limit(2);
            EXPECT_EQ(hashMask(gaussianMask(m, sigma, true)), expected) << sigma;
        }
        EXPECT_EQ(hashMask(gaussianMask(m, sigma, true)), expected) << sigma;
        for (const Dims& t : tiles)
            EXPECT_EQ(hashMask(detail::gaussianMaskWithTiles(m, sigma, t, true)), expected)
                << sigma << " " << formatDims(t);
    }
    EXPECT_THROW(detail::gaussianMaskWithTiles(m, 1.0, {32, 8, 8}), UsageError);
}

TEST(GaussianSmoothing, BadInput) {
    const Mask m = blobMask({20, 20, 20}, 3, 5, 1);
    EXPECT_THROW(gaussianMask(m, 0.0), InputError);
    EXPECT_THROW(gaussianMask(m, -1.0), InputError);
    EXPECT_THROW(gaussianMask(m, std::nan("")), InputError);
    EXPECT_THROW(gaussianMask(m, INFINITY), InputError);
    EXPECT_THROW(gaussianMask(withSpacing(m, {1, 0, 1}), 1.0), InputError);
    EXPECT_THROW(gaussianMask(withSpacing(m, {1, 1, std::nan("")}), 1.0), InputError);
    // A kernel of more than 512 voxels per side is refused (a sigma in mm read as voxels).
    EXPECT_THROW(gaussianMask(withSpacing(m, {0.01, 1, 1}), 2.0), InputError);
    try {
        gaussianMask(m, -1.0);
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("sigma"), std::string::npos);
    }
}
