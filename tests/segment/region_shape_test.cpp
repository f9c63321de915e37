// Region shapes against per-voxel references (the voxel centre's world position through
// worldFromVoxel, tested against the shape), on a plain grid and on an oblique, registered grid
// with a far origin; exact counts on shapes through voxel centres; clipping; bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include <glm/gtc/matrix_transform.hpp>

#include "atlas/core/error.h"
#include "segment/region_shape.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

// Anisotropic, oblique (direction rotated about an axis), registered (rotated, scaled by 1.07,
// translated) and far from the origin.
Geometry obliqueGeometry() {
    Geometry g;
    g.spacing = {0.7, 0.45, 1.3};
    g.origin = {-1250.5, 830.25, 4021.0};
    g.direction =
        glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.31, glm::normalize(glm::dvec3(1, 2, 3))));
    glm::dmat4 reg = glm::translate(glm::dmat4(1.0), glm::dvec3(1201.0, -845.0, -3990.0));
    reg = glm::rotate(reg, -0.47, glm::normalize(glm::dvec3(-2, 1, 0.5)));
    reg = glm::scale(reg, glm::dvec3(1.07));
    g.registration = reg;
    return g;
}

glm::dvec3 world(const Geometry& g, int64_t x, int64_t y, int64_t z) {
    return glm::dvec3(g.worldFromVoxel() * glm::dvec4(double(x), double(y), double(z), 1.0));
}

Mask reference(const Dims& dims, const Geometry& g, const std::function<bool(glm::dvec3)>& in) {
    Mask m(dims, g);
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x)
                if (in(world(g, x, y, z))) m.set(x, y, z, true);
    return m;
}

}  // namespace

TEST(RegionShape, VoxelBoxIsInclusiveAndClipped) {
    const Dims dims{70, 12, 9};
    const Mask m = voxelBoxRegion(dims, Geometry{}, {3, 2, 1}, {66, 5, 1});
    EXPECT_EQ(m.count(), 64 * 4 * 1);
    for (int64_t z = 0; z < 9; ++z)
        for (int64_t y = 0; y < 12; ++y)
            for (int64_t x = 0; x < 70; ++x)
                EXPECT_EQ(m.get(x, y, z), x >= 3 && x <= 66 && y >= 2 && y <= 5 && z == 1);
    const Mask clipped = voxelBoxRegion(dims, Geometry{}, {-5, -5, -5}, {100, 100, 100});
    EXPECT_EQ(clipped.count(), 70 * 12 * 9);
    EXPECT_EQ(clipped.row(3, 3)[1] & ~clipped.lastWordMask(), 0u);
    EXPECT_EQ(voxelBoxRegion(dims, Geometry{}, {70, 0, 0}, {80, 5, 5}).count(), 0);
    EXPECT_EQ(voxelBoxRegion(dims, Geometry{}, {-9, 0, 0}, {-1, 5, 5}).count(), 0);
    EXPECT_EQ(voxelBoxRegion(dims, Geometry{}, {4, 4, 4}, {4, 4, 4}).count(), 1);
    EXPECT_THROW(voxelBoxRegion(dims, Geometry{}, {4, 5, 4}, {4, 4, 4}), InputError);
}

TEST(RegionShape, ExactCountsThroughVoxelCentres) {
    // On the identity grid the boundaries pass exactly through voxel centres, which are in.
    const Dims dims{20, 20, 20};
    const Geometry g;
    EXPECT_EQ(sphereRegion(dims, g, {5, 6, 7}, 0.0).count(), 1);
    EXPECT_EQ(sphereRegion(dims, g, {5, 6, 7}, 1.0).count(), 7);
    EXPECT_EQ(sphereRegion(dims, g, {5, 6, 7}, std::sqrt(2.0) + 1e-9).count(), 19);
    EXPECT_EQ(sphereRegion(dims, g, {5.5, 6.5, 7.5}, 0.87).count(), 8);
    EXPECT_EQ(cylinderRegion(dims, g, {2, 3, 4}, {9, 3, 4}, 0.0).count(), 8);
    EXPECT_EQ(cylinderRegion(dims, g, {2, 3, 4}, {9, 3, 4}, 1.0).count(), 8 * 5);
    EXPECT_EQ(worldBoxRegion(dims, g, {1, 2, 0}, {3, 2, 1}).count(), 3 * 1 * 2);
    EXPECT_EQ(worldBoxRegion(dims, g, {1.1, 2, 0}, {3, 2, 1}).count(), 2 * 1 * 2);
    // Origin and spacing move and scale the world: spacing 2 mm, origin at 100 mm.
    Geometry s;
    s.spacing = {2, 2, 2};
    s.origin = {100, 100, 100};
    const Mask m = sphereRegion(dims, s, {110, 112, 114}, 2.0);  // voxel (5, 6, 7), radius 1 voxel
    EXPECT_EQ(m.count(), 7);
    EXPECT_TRUE(m.get(5, 6, 7) && m.get(4, 6, 7) && m.get(5, 6, 8));
    EXPECT_EQ(m.geometry(), s);
}

TEST(RegionShape, SphereOnAnObliqueRegisteredGrid) {
    const Dims dims{60, 70, 40};
    const Geometry g = obliqueGeometry();
    const glm::dvec3 c = world(g, 30, 28, 21) + glm::dvec3(0.31, -0.17, 0.44);
    const double r = 9.3;
    const Mask m = sphereRegion(dims, g, c, r);
    const Mask ref =
        reference(dims, g, [&](glm::dvec3 p) { return glm::dot(p - c, p - c) <= r * r; });
    EXPECT_TRUE(m.sameBits(ref)) << m.count() << " vs " << ref.count();
    EXPECT_GT(m.count(), 1000);
    // Clipped: a sphere around a corner of the volume.
    const glm::dvec3 corner = world(g, 0, 69, 0);
    const Mask clipped = sphereRegion(dims, g, corner, 6.0);
    EXPECT_TRUE(clipped.sameBits(reference(
        dims, g, [&](glm::dvec3 p) { return glm::dot(p - corner, p - corner) <= 36.0; })));
    EXPECT_GT(clipped.count(), 0);
    EXPECT_EQ(sphereRegion(dims, g, world(g, -40, 0, 0), 10.0).count(), 0);
}

TEST(RegionShape, CylinderOnAnObliqueRegisteredGrid) {
    const Dims dims{60, 70, 40};
    const Geometry g = obliqueGeometry();
    const glm::dvec3 p0 = world(g, 8, 12, 5) + glm::dvec3(0.2, 0.1, -0.3);
    const glm::dvec3 p1 = world(g, 50, 61, 33);  // reaches out past the border at r = 5 mm
    const double r = 5.2;
    auto inside = [&](glm::dvec3 p) {
        const glm::dvec3 ab = p1 - p0, d = p - p0;
        const double len2 = glm::dot(ab, ab), t = glm::dot(d, ab);
        if (t < 0 || t > len2) return false;
        const glm::dvec3 e = d - (t / len2) * ab;
        return glm::dot(e, e) <= r * r;
    };
    const Mask m = cylinderRegion(dims, g, p0, p1, r);
    EXPECT_TRUE(m.sameBits(reference(dims, g, inside)));
    EXPECT_GT(m.count(), 2000);
    // Flat caps: beyond p1 along the axis nothing is set (unlike a capsule).
    const glm::dvec3 axis = glm::normalize(p1 - p0);
    for (int64_t z = 0; z < 40; ++z)
        for (int64_t y = 0; y < 70; ++y)
            for (int64_t x = 0; x < 60; ++x)
                if (m.get(x, y, z)) {
                    const double t = glm::dot(world(g, x, y, z) - p0, axis);
                    EXPECT_GE(t, 0.0);
                    EXPECT_LE(t, glm::length(p1 - p0));
                }
}

TEST(RegionShape, WorldBoxOnAnObliqueRegisteredGrid) {
    const Dims dims{60, 70, 40};
    const Geometry g = obliqueGeometry();
    const glm::dvec3 c = world(g, 25, 35, 20);
    const glm::dvec3 lo = c - glm::dvec3(11.3, 6.2, 8.9), hi = c + glm::dvec3(7.7, 9.1, 4.3);
    const Mask m = worldBoxRegion(dims, g, lo, hi);
    const Mask ref = reference(dims, g, [&](glm::dvec3 p) {
        return lo.x <= p.x && p.x <= hi.x && lo.y <= p.y && p.y <= hi.y && lo.z <= p.z &&
               p.z <= hi.z;
    });
    EXPECT_TRUE(m.sameBits(ref));
    EXPECT_GT(m.count(), 3000);
    // A box larger than the volume holds every voxel.
    const glm::dvec3 huge(1e7);
    EXPECT_EQ(worldBoxRegion(dims, g, c - huge, c + huge).count(), 60 * 70 * 40);
    EXPECT_EQ(sphereRegion(dims, g, c, 1e200).count(), 60 * 70 * 40);
}

TEST(RegionShape, BadInputThrows) {
    const Dims dims{10, 10, 10};
    const Geometry g;
    auto expectError = [](const std::function<void()>& f, const std::string& word) {
        try {
            f();
            ADD_FAILURE() << "no error for " << word;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
        }
    };
    expectError([&] { sphereRegion(dims, g, {NAN, 1, 1}, 2.0); }, "centre");
    expectError([&] { sphereRegion(dims, g, {1, 1, 1}, -1.0); }, "radius");
    expectError([&] { sphereRegion(dims, g, {1, 1, 1}, INFINITY); }, "radius");
    expectError([&] { sphereRegion(dims, g, {1, 1, 1}, NAN); }, "radius");
    expectError([&] { cylinderRegion(dims, g, {1, 1, 1}, {1, 1, 1}, 2.0); }, "differ");
    expectError([&] { cylinderRegion(dims, g, {1, 1, 1}, {1, INFINITY, 1}, 2.0); }, "p1");
    expectError([&] { cylinderRegion(dims, g, {1, 1, 1}, {3, 1, 1}, -0.5); }, "radius");
    expectError([&] { worldBoxRegion(dims, g, {1, 1, 1}, {0, 2, 2}); }, "lo must be <= hi");
    expectError([&] { worldBoxRegion(dims, g, {1, 1, -INFINITY}, {2, 2, 2}); }, "lo");
    expectError([&] { voxelBoxRegion(dims, g, {1, 1, 3}, {2, 2, 2}); }, "axis z");
    expectError([&] { sphereRegion(dims, Geometry{{1, 0, 1}}, {1, 1, 1}, 1.0); }, "spacing");
    Geometry singular;
    singular.registration = glm::dmat4(0.0);
    expectError([&] { worldBoxRegion(dims, singular, {0, 0, 0}, {1, 1, 1}); }, "registration");
}
