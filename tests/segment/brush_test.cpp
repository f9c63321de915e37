// Brush strokes against per-voxel references: a point is the ellipsoid of voxels within r mm on
// an anisotropic grid, a straight stroke is a capsule, a polyline is the union of its capsules
// (with no gaps at the joints, and independent of the direction of drawing), a 2-D brush paints
// disks on its slice only, strokes clip at the volume, and bad input throws.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "atlas/core/error.h"
#include "segment/brush.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

// Squared mm distance from voxel centre v to the segment a-b (voxel coordinates).
double distance2(const glm::dvec3& v, const glm::dvec3& a, const glm::dvec3& b,
                 const glm::dvec3& s) {
    const glm::dvec3 d = (v - a) * s, ab = (b - a) * s;
    const double len2 = glm::dot(ab, ab);
    const double t = len2 > 0 ? std::clamp(glm::dot(d, ab) / len2, 0.0, 1.0) : 0.0;
    const glm::dvec3 e = d - t * ab;
    return glm::dot(e, e);
}

// The reference: voxel by voxel, the minimum over segments. Also checks that no voxel centre is
// within 1e-9 mm^2 of the boundary, so the comparison cannot hinge on rounding.
Mask reference(const std::vector<glm::dvec3>& points, double r, const Dims& dims, const Geometry& g,
               std::optional<int> planeAxis = std::nullopt) {
    Mask m(dims, g);
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x) {
                const glm::dvec3 v{double(x), double(y), double(z)};
                if (planeAxis && v[*planeAxis] != points[0][*planeAxis]) continue;
                double best = INFINITY;
                for (size_t i = 0; i < std::max<size_t>(1, points.size() - 1); ++i)
                    best = std::min(
                        best, distance2(v, points[i], points[std::min(i + 1, points.size() - 1)],
                                        g.spacing));
                EXPECT_GT(std::abs(best - r * r), 1e-9) << "tie at " << x << "," << y << "," << z;
                if (best <= r * r) m.set(x, y, z, true);
            }
    return m;
}

}  // namespace

TEST(Brush, PointIsTheEllipsoidWithinTheRadius) {
    const Geometry g{{0.4, 0.7, 1.3}};
    const Dims dims{40, 30, 20};
    const glm::dvec3 p{17.3, 12.6, 9.2};
    const double r = 3.1;
    const Mask m = brushMask({r, {p}, std::nullopt}, dims, g);
    EXPECT_EQ(m.geometry(), g);
    int64_t expected = 0;
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x) {
                const double dx = (double(x) - p.x) * 0.4, dy = (double(y) - p.y) * 0.7,
                             dz = (double(z) - p.z) * 1.3;
                const bool in = dx * dx + dy * dy + dz * dz <= r * r;
                expected += in;
                EXPECT_EQ(m.get(x, y, z), in) << x << "," << y << "," << z;
            }
    EXPECT_EQ(m.count(), expected);
    // The semi-axes are r / spacing voxels (7.75 in x, 4.43 in y, 2.38 in z): through the voxel
    // nearest the centre, row (13, 9) holds x = 10..24.
    for (int64_t x = 0; x < dims[0]; ++x) EXPECT_EQ(m.get(x, 13, 9), x >= 10 && x <= 24) << x;
}

TEST(Brush, StraightStrokeIsACapsule) {
    const Geometry g{{0.5, 0.8, 1.1}};
    const Dims dims{40, 30, 22};
    const std::vector<glm::dvec3> pts{{5.2, 6.1, 4.4}, {30.7, 20.3, 14.9}};
    const Mask m = brushMask({2.7, pts, std::nullopt}, dims, g);
    const Mask ref = reference(pts, 2.7, dims, g);
    EXPECT_TRUE(m.sameBits(ref)) << m.count() << " vs " << ref.count();
    EXPECT_GT(m.count(), 1000);
    // Along each axis, nearly along x, and a long diagonal (rows are cut to the cylinder's
    // chord, or keep the box when the stroke runs close to x).
    const Dims big{130, 90, 70};
    const std::vector<std::vector<glm::dvec3>> strokes{
        {{3.3, 40.2, 30.1}, {120.6, 40.2, 30.1}},  {{60.1, 2.2, 30.4}, {60.1, 85.7, 30.4}},
        {{60.6, 40.3, 1.2}, {60.6, 40.3, 66.5}},   {{2.1, 30.2, 20.3}, {127.7, 36.9, 22.2}},
        {{-5.2, -3.3, -4.1}, {135.6, 95.2, 74.9}}, {{120.3, 4.4, 60.2}, {8.8, 80.1, 3.3}}};
    for (const auto& stroke : strokes) {
        const Mask got = brushMask({3.05, stroke, std::nullopt}, big, g);
        const Mask want = reference(stroke, 3.05, big, g);
        EXPECT_TRUE(got.sameBits(want)) << got.count() << " vs " << want.count();
    }
}

TEST(Brush, PolylineIsTheUnionOfCapsulesInAnyDirection) {
    const Geometry g{{0.33, 0.33, 1.0}};
    const Dims dims{100, 90, 12};
    std::vector<glm::dvec3> pts{{10.5, 10.2, 5.0}, {80.3, 12.7, 6.4}, {15.1, 30.9, 5.2},
                                {60.0, 75.5, 3.3}, {60.0, 75.5, 3.3}, {62.4, 20.2, 8.8}};
    const Mask m = brushMask({1.9, pts, std::nullopt}, dims, g);
    EXPECT_TRUE(m.sameBits(reference(pts, 1.9, dims, g)));
    std::reverse(pts.begin(), pts.end());
    EXPECT_TRUE(brushMask({1.9, pts, std::nullopt}, dims, g).sameBits(m));
    // Threads do not matter.
    EXPECT_EQ(hashMask(brushMask({1.9, pts, std::nullopt}, dims, g, false)), hashMask(m));
}

TEST(Brush, TwoDimensionalBrushPaintsDisksOnItsSliceOnly) {
    const Geometry g{{0.6, 0.9, 1.7}};
    const Dims dims{50, 40, 30};
    for (int axis = 0; axis < 3; ++axis) {
        std::vector<glm::dvec3> pts{{12.3, 10.6, 9.4}, {30.2, 25.1, 20.7}, {18.8, 30.4, 7.9}};
        for (auto& p : pts) p[axis] = 7.0;
        const Mask m = brushMask({2.35, pts, axis}, dims, g);
        const Mask ref = reference(pts, 2.35, dims, g, axis);
        EXPECT_TRUE(m.sameBits(ref)) << "axis " << axis;
        EXPECT_GT(m.count(), 50);
        // The 3-D brush on the same points, cut at the slice, is the same.
        Mask cut = brushMask({2.35, pts, std::nullopt}, dims, g);
        for (int64_t z = 0; z < dims[2]; ++z)
            for (int64_t y = 0; y < dims[1]; ++y)
                for (int64_t x = 0; x < dims[0]; ++x)
                    if (std::array<int64_t, 3>{x, y, z}[size_t(axis)] != 7) cut.set(x, y, z, false);
        EXPECT_TRUE(m.sameBits(cut)) << "axis " << axis;
    }
    // A 2-D stroke on a slice outside the volume paints nothing.
    EXPECT_EQ(brushMask({3.0, {{5, 5, 30}, {9, 9, 30}}, 2}, dims, g).count(), 0);
    EXPECT_EQ(brushMask({3.0, {{5, -1, 5}}, 1}, dims, g).count(), 0);
}

TEST(Brush, StrokesClipAtTheVolume) {
    const Geometry g{{1.0, 0.5, 2.0}};
    const Dims dims{70, 20, 10};  // more than one word per row
    const std::vector<glm::dvec3> pts{{-8.2, -3.1, 4.4}, {75.6, 10.3, 5.2}};
    const Mask m = brushMask({3.3, pts, std::nullopt}, dims, g);
    EXPECT_TRUE(m.sameBits(reference(pts, 3.3, dims, g)));
    EXPECT_TRUE(m.get(69, 9, 5));
    for (int64_t z = 0; z < 10; ++z)
        for (int64_t y = 0; y < 20; ++y) EXPECT_EQ(m.row(y, z)[1] & ~m.lastWordMask(), 0u);
    EXPECT_EQ(brushMask({2.0, {{-10, -10, -10}, {-5, -20, 3}}, std::nullopt}, dims, g).count(), 0);
    EXPECT_EQ(brushMask({2.0, {{5, 5, 5}}, std::nullopt}, {0, 0, 0}, g).count(), 0);
    // A small stroke in a large volume touches only its box, and is still exact.
    const Dims big{1024, 512, 256};
    const Mask small = brushMask(
        {1.5, {{500.2, 300.7, 200.1}, {503.9, 301.2, 201.8}}, std::nullopt}, big, Geometry{});
    int64_t expected = 0;
    for (int64_t z = 195; z < 207; ++z)
        for (int64_t y = 295; y < 307; ++y)
            for (int64_t x = 495; x < 510; ++x) {
                const bool in = distance2({double(x), double(y), double(z)}, {500.2, 300.7, 200.1},
                                          {503.9, 301.2, 201.8}, {1, 1, 1}) <= 1.5 * 1.5;
                expected += in;
                EXPECT_EQ(small.get(x, y, z), in);
            }
    EXPECT_EQ(small.count(), expected);
}

TEST(Brush, BadInputThrows) {
    const Dims dims{10, 10, 10};
    const Geometry g;
    auto expectError = [&](const BrushStroke& s, const Geometry& geo, const std::string& word) {
        try {
            brushMask(s, dims, geo);
            ADD_FAILURE() << "no error for " << word;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
        }
    };
    expectError({1.0, {}, std::nullopt}, g, "point");
    expectError({0.0, {{1, 1, 1}}, std::nullopt}, g, "radius");
    expectError({-2.0, {{1, 1, 1}}, std::nullopt}, g, "radius");
    expectError({NAN, {{1, 1, 1}}, std::nullopt}, g, "radius");
    expectError({INFINITY, {{1, 1, 1}}, std::nullopt}, g, "radius");
    expectError({1.0, {{1, 1, 1}, {NAN, 2, 2}}, std::nullopt}, g, "point 1");
    expectError({1.0, {{1, -INFINITY, 1}}, std::nullopt}, g, "point 0");
    expectError({1.0, {{1, 1e300, 1}}, std::nullopt}, g, "point 0");
    expectError({1.0, {{1, 1, 1}}, std::nullopt}, Geometry{{1.0, 0.0, 1.0}}, "spacing");
    expectError({1.0, {{1, 1, 1}}, std::nullopt}, Geometry{{1.0, 1.0, NAN}}, "spacing");
    expectError({1.0, {{1, 1, 1}}, 3}, g, "planeAxis");
    expectError({1.0, {{1, 1, 1}}, -1}, g, "planeAxis");
    expectError({1.0, {{1, 1, 2}, {3, 3, 3}}, 2}, g, "point 1");
    expectError({1.0, {{1, 1, 2.5}}, 2}, g, "integer");
}
