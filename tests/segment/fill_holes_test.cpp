// Hole filling against exact expectations (a hollow ball, cavities opening to the border or leaving
// the region, diagonal gaps per connectivity, tubes slice by slice along each axis) and against a
// naive breadth-first flood fill of the background from the border, on random masks of awkward
// sizes, in 3-D and per slice.
#include <gtest/gtest.h>

#include <deque>
#include <random>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/components.h"
#include "segment/fill_holes.h"
#include "segment/mask_test_support.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

const Connectivity kConnectivities[] = {Connectivity::Face6, Connectivity::FaceEdge18,
                                        Connectivity::Full26};

// Neighbour offsets of a connectivity; in 2-D (normal to `axis`) only those in the plane, where 6
// leaves the 4 in-plane faces and 18 and 26 all 8 in-plane neighbours.
std::vector<Dims> offsetsOf(Connectivity c, int axis = -1) {
    std::vector<Dims> out;
    for (int64_t dz = -1; dz <= 1; ++dz)
        for (int64_t dy = -1; dy <= 1; ++dy)
            for (int64_t dx = -1; dx <= 1; ++dx) {
                const Dims d{dx, dy, dz};
                const int64_t l1 = std::abs(dx) + std::abs(dy) + std::abs(dz);
                if (l1 == 0) continue;
                if (axis >= 0 && d[size_t(axis)] != 0) continue;
                if (c == Connectivity::Face6 && l1 > 1) continue;
                if (c == Connectivity::FaceEdge18 && l1 > 2) continue;
                out.push_back(d);
            }
    return out;
}

// The definition: flood the background from every background voxel on the border (of the volume,
// or in 2-D of the slice) or outside the region; the background not reached is filled.
Mask naiveFill(const Mask& m, Connectivity c, const Mask* region, int axis = -1) {
    const std::vector<Dims> offsets = offsetsOf(c, axis);
    Mask reached(m.dims());
    std::deque<Dims> queue;
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x) {
                if (m.get(x, y, z)) continue;
                const Dims p{x, y, z};
                bool border = false;
                for (int a = 0; a < 3; ++a)
                    if (a != axis && (p[size_t(a)] == 0 || p[size_t(a)] == m.dim(a) - 1))
                        border = true;
                if (border || (region && !region->get(x, y, z))) {
                    reached.set(x, y, z, true);
                    queue.push_back(p);
                }
            }
    while (!queue.empty()) {
        const Dims p = queue.front();
        queue.pop_front();
        for (const Dims& d : offsets) {
            const int64_t x = p[0] + d[0], y = p[1] + d[1], z = p[2] + d[2];
            if (m.contains(x, y, z) && !m.get(x, y, z) && !reached.get(x, y, z)) {
                reached.set(x, y, z, true);
                queue.push_back({x, y, z});
            }
        }
    }
    Mask out(m.dims(), m.geometry());
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x)
                if (m.get(x, y, z) || !reached.get(x, y, z)) out.set(x, y, z, true);
    return out;
}

Mask ball(const Dims& dims, const glm::dvec3& centre, double r) {
    Mask m(dims);
    paintSphere(m, centre, r);
    return m;
}

Mask minus(const Mask& a, const Mask& b) {
    Mask out = a;
    for (int64_t i = 0; i < out.wordCount(); ++i) out.words()[i] &= ~b.words()[i];
    return out;
}

// A hollow cylinder along `axis` through the whole volume (open at both ends), and its solid.
Mask tube(const Dims& dims, int axis, double outer, double inner, bool solid) {
    Mask m(dims);
    const std::array<int, 2> uv = axis == 0   ? std::array<int, 2>{1, 2}
                                  : axis == 1 ? std::array<int, 2>{0, 2}
                                              : std::array<int, 2>{0, 1};
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x) {
                const Dims p{x, y, z};
                const double du = double(p[size_t(uv[0])]) - 0.5 * double(dims[size_t(uv[0])] - 1);
                const double dv = double(p[size_t(uv[1])]) - 0.5 * double(dims[size_t(uv[1])] - 1);
                const double r2 = du * du + dv * dv;
                if (r2 <= outer * outer && (solid || r2 > inner * inner)) m.set(x, y, z, true);
            }
    return m;
}

const Dims kAwkward[] = {{67, 13, 9}, {13, 67, 9}, {9, 13, 67}, {64, 5, 7}, {130, 3, 4},
                         {1, 1, 1},   {2, 1, 3},   {1, 9, 1},   {65, 66, 2}};

}  // namespace

TEST(FillHoles, HollowBallFilledIsTheSolidBall) {
    const Dims d{41, 40, 43};
    const glm::dvec3 c(20, 19.5, 21);
    const Mask solid = ball(d, c, 15);
    const Mask hollow = minus(solid, ball(d, c, 10));
    ASSERT_LT(hollow.count(), solid.count());
    for (Connectivity bg : kConnectivities) {
        EXPECT_TRUE(fillHoles(hollow, bg).sameBits(solid)) << int(bg);
        EXPECT_TRUE(fillHoles(solid, bg).sameBits(solid)) << int(bg);
    }
}

TEST(FillHoles, CavityOpenToTheBorderIsNotFilled) {
    const Dims d{30, 30, 30};
    Mask m(d);
    for (int64_t z = 5; z < 25; ++z)
        for (int64_t y = 5; y < 25; ++y)
            for (int64_t x = 0; x < 25; ++x) m.set(x, y, z, true);
    // Two cavities: one closed, one opening into x = 0 through a channel along x.
    Mask closed(d), open(d);
    for (int64_t z = 10; z < 14; ++z)
        for (int64_t y = 10; y < 14; ++y) {
            for (int64_t x = 10; x < 14; ++x) closed.set(x, y, z, true);
            for (int64_t x = 0; x < 6; ++x) open.set(x, y + 6, z + 6, true);
        }
    const Mask holed = minus(minus(m, closed), open);
    for (Connectivity bg : kConnectivities) {
        const Mask filled = fillHoles(holed, bg);
        EXPECT_TRUE(filled.sameBits(minus(m, open))) << int(bg);
    }
}

TEST(FillHoles, CavityLeavingTheRegionIsNotFilled) {
    const Dims d{41, 41, 41};
    const glm::dvec3 c(20, 20, 20);
    const Mask solid = ball(d, c, 15);
    const Mask cavity = ball(d, c, 10);
    const Mask hollow = minus(solid, cavity);
    // The region holds the whole cavity (not the whole ball): filled. It leaves out one voxel of
    // the cavity: not filled. One voxel outside the ball left out changes nothing.
    Mask region(d);
    for (int64_t z = 5; z < 36; ++z)
        for (int64_t y = 8; y < 33; ++y)
            for (int64_t x = 9; x < 32; ++x) region.set(x, y, z, true);
    EXPECT_TRUE(fillHoles(hollow, Connectivity::Face6, &region).sameBits(solid));
    Mask notAll = region;
    notAll.set(20, 20, 30, false);  // on the cavity's surface (distance 10)
    ASSERT_TRUE(cavity.get(20, 20, 30));
    for (Connectivity bg : kConnectivities)
        EXPECT_TRUE(fillHoles(hollow, bg, &notAll).sameBits(hollow)) << int(bg);
    Mask full(d);
    for (int64_t i = 0; i < full.wordCount(); ++i) full.words()[i] = ~uint64_t(0);
    full.clearPadding();
    full.set(0, 0, 0, false);
    EXPECT_TRUE(fillHoles(hollow, Connectivity::Face6, &full).sameBits(solid));
    // An empty region leaves no hole.
    const Mask none(d);
    EXPECT_TRUE(fillHoles(hollow, Connectivity::Face6, &none).sameBits(hollow));
}

TEST(FillHoles, DiagonalGapsDependOnConnectivity) {
    const Dims d{7, 7, 7};
    Mask full(d);
    for (int64_t z = 0; z < 7; ++z)
        for (int64_t y = 0; y < 7; ++y)
            for (int64_t x = 0; x < 7; ++x) full.set(x, y, z, true);
    // A chain of edge neighbours from the centre to the border: a hole for 6 only (each voxel but
    // the border one is then its own hole).
    Mask edgeChain = full;
    for (int64_t i = 0; i <= 3; ++i) edgeChain.set(i, i, 3, false);
    Mask expected6 = full;
    expected6.set(0, 0, 3, false);
    EXPECT_TRUE(fillHoles(edgeChain, Connectivity::Face6).sameBits(expected6));
    EXPECT_TRUE(fillHoles(edgeChain, Connectivity::FaceEdge18).sameBits(edgeChain));
    EXPECT_TRUE(fillHoles(edgeChain, Connectivity::Full26).sameBits(edgeChain));
    // A chain of vertex neighbours: a hole for 6 and 18, open for 26.
    Mask vertexChain = full;
    for (int64_t i = 0; i <= 3; ++i) vertexChain.set(i, i, i, false);
    Mask expected = full;
    expected.set(0, 0, 0, false);
    EXPECT_TRUE(fillHoles(vertexChain, Connectivity::Face6).sameBits(expected));
    EXPECT_TRUE(fillHoles(vertexChain, Connectivity::FaceEdge18).sameBits(expected));
    EXPECT_TRUE(fillHoles(vertexChain, Connectivity::Full26).sameBits(vertexChain));
}

TEST(FillHoles, EmptyFullAndDegenerateMasks) {
    for (const Dims& d : kAwkward) {
        const Mask empty(d);
        EXPECT_TRUE(fillHoles(empty).sameBits(empty));
        Mask full(d);
        for (int64_t i = 0; i < full.wordCount(); ++i) full.words()[i] = ~uint64_t(0);
        full.clearPadding();
        EXPECT_TRUE(fillHoles(full).sameBits(full));
        for (int axis = 0; axis < 3; ++axis) {
            EXPECT_TRUE(fillHolesPerSlice(empty, axis).sameBits(empty));
            EXPECT_TRUE(fillHolesPerSlice(full, axis).sameBits(full));
        }
    }
    const Mask zero({0, 4, 4});
    EXPECT_TRUE(fillHoles(zero).sameBits(zero));
    EXPECT_TRUE(fillHolesPerSlice(zero, 0).sameBits(zero));
}

TEST(FillHoles, MatchesFloodFillOnRandomMasks) {
    uint64_t seed = 1;
    for (const Dims& d : kAwkward)
        for (double density : {0.5, 0.7, 0.85})
            for (Connectivity bg : kConnectivities) {
                const Mask m = randomMask(d, density, seed++);
                EXPECT_TRUE(fillHoles(m, bg).sameBits(naiveFill(m, bg, nullptr)))
                    << formatDims(d) << " density " << density << " bg " << int(bg);
                const Mask region = randomMask(d, 0.97, seed++);
                EXPECT_TRUE(fillHoles(m, bg, &region).sameBits(naiveFill(m, bg, &region)))
                    << formatDims(d) << " density " << density << " bg " << int(bg) << " region";
            }
}

TEST(FillHolesPerSlice, MatchesSliceFloodFillOnRandomMasks) {
    uint64_t seed = 100;
    for (const Dims& d : kAwkward)
        for (double density : {0.55, 0.75})
            for (Connectivity bg : kConnectivities)
                for (int axis = 0; axis < 3; ++axis) {
                    const Mask m = randomMask(d, density, seed++);
                    EXPECT_TRUE(
                        fillHolesPerSlice(m, axis, bg).sameBits(naiveFill(m, bg, nullptr, axis)))
                        << formatDims(d) << " density " << density << " bg " << int(bg) << " axis "
                        << axis;
                    const Mask region = randomMask(d, 0.95, seed++);
                    EXPECT_TRUE(fillHolesPerSlice(m, axis, bg, &region)
                                    .sameBits(naiveFill(m, bg, &region, axis)))
                        << formatDims(d) << " density " << density << " bg " << int(bg) << " axis "
                        << axis << " region";
                }
}

TEST(FillHolesPerSlice, TubeIsFilledOnlyAcrossItsAxis) {
    const Dims d{37, 42, 29};
    for (int axis = 0; axis < 3; ++axis) {
        const Mask hollow = tube(d, axis, 12, 7, false);
        const Mask solid = tube(d, axis, 12, 7, true);
        ASSERT_LT(hollow.count(), solid.count());
        // The lumen reaches the border at both ends, so in 3-D it is no hole.
        EXPECT_TRUE(fillHoles(hollow).sameBits(hollow)) << axis;
        for (int sliceAxis = 0; sliceAxis < 3; ++sliceAxis)
            for (Connectivity bg : kConnectivities) {
                const Mask filled = fillHolesPerSlice(hollow, sliceAxis, bg);
                EXPECT_TRUE(filled.sameBits(sliceAxis == axis ? solid : hollow))
                    << "tube along " << axis << ", slices along " << sliceAxis << ", bg "
                    << int(bg);
            }
    }
}

TEST(FillHoles, IndependentOfThreadsAndKeepsGeometry) {
    Geometry g;
    g.spacing = {0.5, 0.7, 2.0};
    g.origin = {10, -20, 30};
    Mask m = randomMask({131, 70, 45}, 0.72, 9);
    m.geometry() = g;
    const Mask region = randomMask(m.dims(), 0.99, 10);
    ThreadLimit limit(2);
    for (Connectivity bg : kConnectivities) {
        const Mask a = fillHoles(m, bg, &region, true);
        EXPECT_EQ(hashMask(a), hashMask(fillHoles(m, bg, &region, false)));
        EXPECT_EQ(a.geometry(), g);
        EXPECT_GT(a.count(), m.count());
        for (int axis = 0; axis < 3; ++axis) {
            const Mask s = fillHolesPerSlice(m, axis, bg, nullptr, true);
            EXPECT_EQ(hashMask(s), hashMask(fillHolesPerSlice(m, axis, bg, nullptr, false)));
            EXPECT_EQ(s.geometry(), g);
        }
    }
}

TEST(FillHoles, BadInputThrows) {
    const Mask m = randomMask({10, 11, 12}, 0.6, 3);
    const Mask wrong({10, 11, 13});
    EXPECT_THROW(fillHoles(m, Connectivity::Face6, &wrong), InputError);
    EXPECT_THROW(fillHolesPerSlice(m, 2, Connectivity::Face6, &wrong), InputError);
    try {
        fillHolesPerSlice(m, 3);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("axis 3"), std::string::npos) << e.what();
    }
    EXPECT_THROW(fillHolesPerSlice(m, -1), InputError);
}
