// Connected components against exact expectations (diagonal configurations per connectivity,
// raster-order ids, sizes) and against a naive breadth-first flood fill on random masks; the
// selection of components by seeds, the largest and a minimum size.
#include <gtest/gtest.h>

#include <deque>
#include <random>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/mask_test_support.h"
#include "segment/components.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

Mask maskOf(const Dims& dims, const std::vector<Dims>& voxels) {
    Mask m(dims);
    for (const Dims& v : voxels) m.set(v[0], v[1], v[2], true);
    return m;
}

// Raster-order breadth-first flood fill: the definition of the labelling.
Volume<uint32_t> naiveLabels(const Mask& m, Connectivity c, std::vector<int64_t>& sizes) {
    std::vector<Dims> offsets;
    for (int64_t dz = -1; dz <= 1; ++dz)
        for (int64_t dy = -1; dy <= 1; ++dy)
            for (int64_t dx = -1; dx <= 1; ++dx) {
                const int64_t l1 = std::abs(dx) + std::abs(dy) + std::abs(dz);
                if (l1 == 0) continue;
                if (c == Connectivity::Face6 && l1 > 1) continue;
                if (c == Connectivity::FaceEdge18 && l1 > 2) continue;
                offsets.push_back({dx, dy, dz});
            }
    Volume<uint32_t> labels(m.dims(), 0);
    sizes.clear();
    uint32_t next = 0;
    std::deque<Dims> queue;
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x) {
                if (!m.get(x, y, z) || labels(x, y, z)) continue;
                const uint32_t id = ++next;
                int64_t size = 0;
                labels(x, y, z) = id;
                queue.push_back({x, y, z});
                while (!queue.empty()) {
                    const Dims p = queue.front();
                    queue.pop_front();
                    ++size;
                    for (const Dims& d : offsets) {
                        const int64_t xx = p[0] + d[0], yy = p[1] + d[1], zz = p[2] + d[2];
                        if (m.contains(xx, yy, zz) && m.get(xx, yy, zz) && !labels(xx, yy, zz)) {
                            labels(xx, yy, zz) = id;
                            queue.push_back({xx, yy, zz});
                        }
                    }
                }
                sizes.push_back(size);
            }
    return labels;
}

int64_t countOf(const Mask& m, Connectivity c) { return labelComponents(m, c).count; }

const Connectivity kConnectivities[] = {Connectivity::Face6, Connectivity::FaceEdge18,
                                        Connectivity::Full26};

}  // namespace

TEST(Components, DiagonalNeighboursDependOnConnectivity) {
    const Dims d{4, 4, 4};
    struct Case {
        std::vector<Dims> voxels;
        int64_t c6, c18, c26;
    };
    const Case cases[] = {
        {{{0, 0, 0}, {1, 0, 0}}, 1, 1, 1},             // face along x (same run)
        {{{0, 0, 0}, {2, 0, 0}}, 2, 2, 2},             // a gap along x
        {{{0, 0, 0}, {0, 1, 0}}, 1, 1, 1},             // face along y
        {{{0, 0, 0}, {0, 0, 1}}, 1, 1, 1},             // face along z
        {{{0, 0, 0}, {1, 1, 0}}, 2, 1, 1},             // edge in the xy plane
        {{{1, 0, 0}, {0, 1, 0}}, 2, 1, 1},             // edge, the other diagonal
        {{{0, 0, 0}, {1, 0, 1}}, 2, 1, 1},             // edge in the xz plane
        {{{0, 0, 0}, {0, 1, 1}}, 2, 1, 1},             // edge in the yz plane: row (y-1, z-1)
        {{{0, 1, 0}, {0, 0, 1}}, 2, 1, 1},             // edge in the yz plane: row (y+1, z-1)
        {{{0, 0, 0}, {1, 1, 1}}, 2, 2, 1},             // corner
        {{{1, 1, 0}, {0, 0, 1}}, 2, 2, 1},             // corner, row (y-1, z-1), x - 1
        {{{0, 1, 0}, {1, 0, 1}}, 2, 2, 1},             // corner, row (y+1, z-1), x + 1
        {{{3, 3, 3}, {2, 2, 2}, {1, 1, 1}}, 3, 3, 1},  // a diagonal chain
        {{{0, 0, 0}, {1, 1, 0}, {2, 2, 0}, {3, 3, 0}}, 4, 1, 1},
    };
    for (const Case& c : cases) {
        const Mask m = maskOf(d, c.voxels);
        EXPECT_EQ(countOf(m, Connectivity::Face6), c.c6);
        EXPECT_EQ(countOf(m, Connectivity::FaceEdge18), c.c18);
        EXPECT_EQ(countOf(m, Connectivity::Full26), c.c26);
    }
}

TEST(Components, IdsFollowRasterOrderOfFirstVoxels) {
    const Dims d{8, 4, 3};
    // Component A starts at (5, 0, 0); B at (0, 1, 0); a U shape C whose two arms start in row
    // (y = 0, z = 1) and join in row y = 2: one component, id 3.
    Mask m(d);
    m.set(5, 0, 0, true);
    m.set(0, 1, 0, true);
    m.set(1, 1, 0, true);
    for (int64_t y = 0; y < 3; ++y) {
        m.set(2, y, 1, true);
        m.set(6, y, 1, true);
    }
    for (int64_t x = 2; x <= 6; ++x) m.set(x, 2, 1, true);
    m.set(7, 3, 2, true);
    const ComponentLabels l = labelComponents(m, Connectivity::Face6);
    ASSERT_EQ(l.count, 4);
    EXPECT_EQ(l.labels(5, 0, 0), 1u);
    EXPECT_EQ(l.labels(0, 1, 0), 2u);
    EXPECT_EQ(l.labels(1, 1, 0), 2u);
    EXPECT_EQ(l.labels(2, 0, 1), 3u);
    EXPECT_EQ(l.labels(6, 0, 1), 3u);
    EXPECT_EQ(l.labels(4, 2, 1), 3u);
    EXPECT_EQ(l.labels(7, 3, 2), 4u);
    EXPECT_EQ(l.labels(0, 0, 0), 0u);
    EXPECT_EQ(l.sizes, (std::vector<int64_t>{1, 2, 9, 1}));
}

TEST(Components, SizesAndLabelsOfKnownShapes) {
    // Three boxes, one touching another only at an edge.
    const Dims d{40, 20, 10};
    Mask m(d);
    auto box = [&](Dims lo, Dims hi) {
        for (int64_t z = lo[2]; z < hi[2]; ++z)
            for (int64_t y = lo[1]; y < hi[1]; ++y)
                for (int64_t x = lo[0]; x < hi[0]; ++x) m.set(x, y, z, true);
    };
    box({0, 0, 0}, {5, 5, 5});      // 125
    box({5, 5, 0}, {8, 8, 2});      // 18, edge contact with the first along z
    box({20, 0, 0}, {40, 20, 10});  // 4000, touching the x border
    EXPECT_EQ(labelComponents(m, Connectivity::Face6).sizes, (std::vector<int64_t>{125, 4000, 18}));
    EXPECT_EQ(labelComponents(m, Connectivity::FaceEdge18).sizes,
              (std::vector<int64_t>{143, 4000}));
    EXPECT_EQ(componentSizes(m, Connectivity::Full26), (std::vector<int64_t>{143, 4000}));
}

TEST(Components, EmptyAndFullMasks) {
    for (const Dims& d : {Dims{0, 0, 0}, Dims{0, 4, 4}, Dims{7, 0, 3}}) {
        const ComponentLabels l = labelComponents(Mask(d), Connectivity::Full26);
        EXPECT_EQ(l.count, 0);
        EXPECT_EQ(l.labels.dims(), d);
    }
    EXPECT_EQ(labelComponents(Mask({65, 6, 17}), Connectivity::Face6).count, 0);
    Mask full({130, 9, 21});
    for (int64_t z = 0; z < 21; ++z)
        for (int64_t y = 0; y < 9; ++y)
            for (int64_t x = 0; x < 130; ++x) full.set(x, y, z, true);
    for (Connectivity c : kConnectivities) {
        const ComponentLabels l = labelComponents(full, c);
        EXPECT_EQ(l.count, 1);
        EXPECT_EQ(l.sizes, (std::vector<int64_t>{130 * 9 * 21}));
    }
}

TEST(Components, RunsAcrossWordBoundaries) {
    for (int64_t nx : {1, 63, 64, 65, 127, 128, 129}) {
        const Dims d{nx, 3, 3};
        Mask m(d);
        for (int64_t x = 0; x < nx; ++x) m.set(x, 1, 1, true);  // one run, the full width
        if (nx > 3) m.set(nx - 1, 0, 0, true);                  // a corner touch at the end
        std::vector<int64_t> sizes;
        for (Connectivity c : kConnectivities) {
            const ComponentLabels l = labelComponents(m, c);
            EXPECT_EQ(l.labels, naiveLabels(m, c, sizes)) << nx;
            EXPECT_EQ(l.sizes, sizes);
        }
    }
}

TEST(Components, MatchesFloodFillOnRandomMasks) {
    const Dims sizes[] = {{37, 23, 41}, {65, 9, 19}, {129, 5, 11}, {3, 47, 29}, {64, 16, 16}};
    uint64_t seed = 7;
    for (const Dims& dims : sizes)
        for (double density : {0.1, 0.3, 0.5, 0.75})
            for (Connectivity c : kConnectivities) {
                const Mask m = randomMask(dims, density, seed++);
                std::vector<int64_t> expectedSizes;
                const Volume<uint32_t> expected = naiveLabels(m, c, expectedSizes);
                const ComponentLabels l = labelComponents(m, c);
                EXPECT_EQ(l.labels, expected)
                    << formatDims(dims) << " " << density << " " << int(c);
                EXPECT_EQ(l.sizes, expectedSizes);
                EXPECT_EQ(l.count, int64_t(expectedSizes.size()));
            }
}

TEST(Components, IndependentOfThreads) {
    // z = 83 spans many slabs, so slab-boundary joins matter.
    const Mask m = randomMask({101, 67, 83}, 0.35, 42);
    for (Connectivity c : kConnectivities) {
        const ComponentLabels serial = labelComponents(m, c, false);
        ComponentLabels one, two;
        {
            ThreadLimit limit(1);
            one = labelComponents(m, c);
        }
        {
            ThreadLimit limit(2);
            two = labelComponents(m, c);
        }
        EXPECT_EQ(serial.labels, one.labels);
        EXPECT_EQ(serial.labels, two.labels);
        EXPECT_EQ(serial.sizes, two.sizes);
        std::vector<int64_t> sizes;
        EXPECT_EQ(serial.labels, naiveLabels(m, c, sizes));
        ThreadLimit limit(2);
        EXPECT_TRUE(selectComponents(m, ComponentChoice::atLeast(3, c))
                        .sameBits(selectComponents(m, ComponentChoice::atLeast(3, c), false)));
    }
}

TEST(Components, RunLabellingMatchesDenseLabels) {
    const Mask m = randomMask({70, 19, 23}, 0.45, 9);
    for (Connectivity c : kConnectivities) {
        const ComponentRuns runs = labelComponentRuns(m, c);
        const ComponentLabels dense = labelComponents(m, c);
        EXPECT_EQ(runs.count, dense.count);
        EXPECT_EQ(runs.sizes, dense.sizes);
        EXPECT_EQ(runs.dims, m.dims());
        ASSERT_EQ(runs.rowStart.size(), size_t(m.rowCount() + 1));
        for (int64_t z = 0; z < m.dim(2); ++z)
            for (int64_t y = 0; y < m.dim(1); ++y) {
                for (int64_t x = 0; x < m.dim(0); ++x)
                    ASSERT_EQ(runs.labelAt(x, y, z), dense.labels(x, y, z));
                const int64_t r = y + m.dim(1) * z;
                for (int64_t i = runs.rowStart[size_t(r)] + 1; i < runs.rowStart[size_t(r + 1)];
                     ++i)
                    EXPECT_LT(runs.runs[size_t(i - 1)].x1, runs.runs[size_t(i)].x0);
            }
        EXPECT_EQ(runs.labelAt(-1, 0, 0), 0u);
        EXPECT_EQ(runs.labelAt(0, 0, m.dim(2)), 0u);
    }
}

TEST(Components, LabelsKeepGeometry) {
    Geometry g;
    g.spacing = {0.33, 0.33, 1};
    Mask m({5, 5, 5}, g);
    m.set(1, 1, 1, true);
    EXPECT_EQ(labelComponents(m, Connectivity::Face6).labels.geometry(), g);
}

TEST(SelectComponents, BySeeds) {
    const Dims d{20, 10, 10};
    Mask m(d);
    for (int64_t x = 0; x < 5; ++x) m.set(x, 2, 2, true);    // id 1
    for (int64_t x = 10; x < 12; ++x) m.set(x, 5, 5, true);  // id 2
    m.set(18, 8, 8, true);                                   // id 3
    const Mask one = selectComponents(m, ComponentChoice::bySeeds({{3, 2, 2}}));
    EXPECT_EQ(one.count(), 5);
    EXPECT_TRUE(one.get(0, 2, 2));
    const Mask two = selectComponents(m, ComponentChoice::bySeeds({{11, 5, 5}, {18, 8, 8}}));
    EXPECT_EQ(two.count(), 3);
    EXPECT_FALSE(two.get(0, 2, 2));
    EXPECT_TRUE(two.get(10, 5, 5));
    // The same seed twice, and two seeds in one component.
    EXPECT_EQ(
        selectComponents(m, ComponentChoice::bySeeds({{0, 2, 2}, {4, 2, 2}, {0, 2, 2}})).count(),
        5);
}

TEST(SelectComponents, ByWorldSeeds) {
    Geometry g;
    g.spacing = {0.5, 0.5, 2.0};
    g.origin = {100, 200, -50};
    Mask m({20, 10, 10}, g);
    for (int64_t x = 0; x < 5; ++x) m.set(x, 2, 2, true);
    m.set(10, 5, 5, true);
    // Voxel (10, 5, 5) is at 105, 202.5, -40 mm; 0.2 mm off still rounds to it.
    const glm::dvec3 world(105.2, 202.4, -40.3);
    const VoxelIndex v = voxelFromWorldSeed(g, world);
    EXPECT_EQ(v, (VoxelIndex{10, 5, 5}));
    const Mask sel = selectComponents(m, ComponentChoice::byWorldSeeds({world}));
    EXPECT_EQ(sel.count(), 1);
    EXPECT_TRUE(sel.get(10, 5, 5));
    EXPECT_EQ(sel.geometry(), g);
    EXPECT_THROW(voxelFromWorldSeed(g, {std::nan(""), 0, 0}), InputError);
    EXPECT_THROW(selectComponents(m, ComponentChoice::byWorldSeeds({{1e300, 0, 0}})), InputError);
}

TEST(SelectComponents, BadSeedsThrowNamingTheSeed) {
    Mask m({8, 8, 8});
    m.set(1, 1, 1, true);
    try {
        selectComponents(m, ComponentChoice::bySeeds({{2, 1, 1}}));
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("(2, 1, 1)"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("background"), std::string::npos) << e.what();
    }
    try {
        selectComponents(m, ComponentChoice::bySeeds({{1, 1, 8}}));
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("(1, 1, 8)"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("outside"), std::string::npos) << e.what();
    }
    EXPECT_THROW(selectComponents(m, ComponentChoice::bySeeds({{-1, 0, 0}})), InputError);
    EXPECT_THROW(selectComponents(m, ComponentChoice::bySeeds({})), InputError);
}

TEST(SelectComponents, CountedReportsTheComponentCount) {
    const Mask m = randomMask({33, 21, 17}, 0.2, 12);
    const ComponentSelection sel =
        selectComponentsCounted(m, ComponentChoice::atLeast(2, Connectivity::Face6));
    EXPECT_EQ(sel.componentCount, int64_t(componentSizes(m, Connectivity::Face6).size()));
    EXPECT_TRUE(
        sel.mask.sameBits(selectComponents(m, ComponentChoice::atLeast(2, Connectivity::Face6))));
}

TEST(SelectComponents, LargestBreaksTiesByLowestId) {
    Mask m({10, 10, 10});
    m.set(0, 0, 0, true);  // 1 voxel, id 1
    m.set(5, 0, 0, true);  // 2 voxels, id 2
    m.set(6, 0, 0, true);
    m.set(0, 5, 5, true);  // 2 voxels, id 3
    m.set(0, 6, 5, true);
    const Mask largest = selectComponents(m, ComponentChoice::largest());
    EXPECT_EQ(largest.count(), 2);
    EXPECT_TRUE(largest.get(5, 0, 0));
    EXPECT_EQ(selectComponents(Mask({5, 5, 5}), ComponentChoice::largest()).count(), 0);
}

TEST(SelectComponents, MinimumSize) {
    const Mask m = randomMask({45, 31, 27}, 0.3, 3);
    for (Connectivity c : kConnectivities) {
        const ComponentLabels l = labelComponents(m, c);
        for (int64_t minSize : {1, 2, 5, 50}) {
            const Mask sel = selectComponents(m, ComponentChoice::atLeast(minSize, c));
            int64_t expected = 0;
            for (int64_t s : l.sizes)
                if (s >= minSize) expected += s;
            EXPECT_EQ(sel.count(), expected);
            for (int64_t z = 0; z < m.dim(2); ++z)
                for (int64_t y = 0; y < m.dim(1); ++y)
                    for (int64_t x = 0; x < m.dim(0); ++x) {
                        const uint32_t id = l.labels(x, y, z);
                        EXPECT_EQ(sel.get(x, y, z), id && l.sizes[id - 1] >= minSize);
                    }
        }
        EXPECT_TRUE(selectComponents(m, ComponentChoice::atLeast(1, c)).sameBits(m));
    }
    EXPECT_THROW(selectComponents(m, ComponentChoice::atLeast(0)), InputError);
}

TEST(Components, ConnectivityFromInt) {
    EXPECT_EQ(connectivityFromInt(6), Connectivity::Face6);
    EXPECT_EQ(connectivityFromInt(18), Connectivity::FaceEdge18);
    EXPECT_EQ(connectivityFromInt(26), Connectivity::Full26);
    EXPECT_THROW(connectivityFromInt(8), InputError);
}

TEST(SelectComponents, NLargestKeepsTheLargestWithTiesByLowestId) {
    Mask m({12, 12, 12});
    m.set(0, 0, 0, true);                                  // id 1: 1 voxel
    for (int64_t x = 4; x < 7; ++x) m.set(x, 0, 0, true);  // id 2: 3 voxels
    m.set(0, 4, 0, true);                                  // id 3: 2 voxels
    m.set(1, 4, 0, true);
    for (int64_t x = 0; x < 3; ++x) m.set(x, 8, 0, true);  // id 4: 3 voxels
    m.set(0, 0, 6, true);                                  // id 5: 2 voxels
    m.set(0, 1, 6, true);
    for (int64_t x = 0; x < 4; ++x) m.set(x, 0, 10, true);  // id 6: 4 voxels
    ASSERT_EQ(componentSizes(m, Connectivity::Full26), (std::vector<int64_t>{1, 3, 2, 3, 2, 4}));
    auto keeps = [&](int64_t n) { return selectComponents(m, ComponentChoice::nLargest(n)); };
    EXPECT_TRUE(keeps(1).sameBits(selectComponents(m, ComponentChoice::largest())));
    EXPECT_EQ(keeps(1).count(), 4);
    EXPECT_TRUE(keeps(1).get(0, 0, 10));
    // 3 and 3: both; then the tie of 2-voxel components 3 and 5 goes to id 3.
    EXPECT_EQ(keeps(3).count(), 10);
    EXPECT_TRUE(keeps(3).get(4, 0, 0) && keeps(3).get(0, 8, 0));
    const Mask four = keeps(4);
    EXPECT_EQ(four.count(), 12);
    EXPECT_TRUE(four.get(0, 4, 0));
    EXPECT_FALSE(four.get(0, 0, 6));
    EXPECT_FALSE(four.get(0, 0, 0));
    EXPECT_TRUE(keeps(6).sameBits(m));
    EXPECT_TRUE(keeps(100).sameBits(m));
    EXPECT_EQ(selectComponents(Mask({5, 5, 5}), ComponentChoice::nLargest(2)).count(), 0);
    EXPECT_THROW(keeps(0), InputError);
    EXPECT_THROW(keeps(-3), InputError);
    const ComponentChoice c = ComponentChoice::nLargest(2, Connectivity::Face6);
    EXPECT_EQ(c.connectivity, Connectivity::Face6);
    EXPECT_EQ(c.count, 2);
}

TEST(SelectComponents, NLargestMatchesSortedSizesOnRandomMasks) {
    const Mask m = randomMask({45, 31, 27}, 0.3, 21);
    for (Connectivity c : kConnectivities) {
        const ComponentLabels l = labelComponents(m, c);
        std::vector<int64_t> order(size_t(l.count));
        for (int64_t i = 0; i < l.count; ++i) order[size_t(i)] = i;
        std::stable_sort(order.begin(), order.end(), [&](int64_t a, int64_t b) {
            return l.sizes[size_t(a)] > l.sizes[size_t(b)];
        });
        for (int64_t n : {1, 2, 7, 50}) {
            std::vector<uint8_t> keep(size_t(l.count) + 1, 0);
            for (int64_t i = 0; i < std::min(n, l.count); ++i)
                keep[size_t(order[size_t(i)] + 1)] = 1;
            const Mask sel = selectComponents(m, ComponentChoice::nLargest(n, c));
            Mask expected(m.dims());
            for (int64_t z = 0; z < m.dim(2); ++z)
                for (int64_t y = 0; y < m.dim(1); ++y)
                    for (int64_t x = 0; x < m.dim(0); ++x)
                        if (keep[l.labels(x, y, z)] && l.labels(x, y, z))
                            expected.set(x, y, z, true);
            EXPECT_TRUE(sel.sameBits(expected)) << int(c) << " n " << n;
            ThreadLimit limit(2);
            EXPECT_EQ(hashMask(sel),
                      hashMask(selectComponents(m, ComponentChoice::nLargest(n, c), false)));
        }
    }
}

TEST(SelectComponents, RemoveSeeds) {
    const Dims d{20, 10, 10};
    Mask m(d);
    for (int64_t x = 0; x < 5; ++x) m.set(x, 2, 2, true);    // id 1
    for (int64_t x = 10; x < 12; ++x) m.set(x, 5, 5, true);  // id 2
    m.set(18, 8, 8, true);                                   // id 3
    const Mask noFirst = selectComponents(m, ComponentChoice::removingSeeds({{3, 2, 2}}));
    EXPECT_EQ(noFirst.count(), 3);
    EXPECT_FALSE(noFirst.get(0, 2, 2));
    EXPECT_TRUE(noFirst.get(10, 5, 5) && noFirst.get(18, 8, 8));
    // Two seeds in one component and the same seed twice.
    EXPECT_EQ(selectComponents(
                  m, ComponentChoice::removingSeeds({{0, 2, 2}, {4, 2, 2}, {0, 2, 2}, {11, 5, 5}}))
                  .count(),
              1);
    EXPECT_EQ(
        selectComponents(m, ComponentChoice::removingSeeds({{0, 2, 2}, {10, 5, 5}, {18, 8, 8}}))
            .count(),
        0);
    // Removing the seeded components is the complement of keeping them, within the mask.
    const Mask r = randomMask({33, 21, 17}, 0.35, 4);
    std::vector<VoxelIndex> seeds;
    for (int64_t z = 0; z < r.dim(2) && seeds.size() < 5; z += 3)
        for (int64_t x = 0; x < r.dim(0); ++x)
            if (r.get(x, 7, z)) {
                seeds.push_back({x, 7, z});
                break;
            }
    ASSERT_EQ(seeds.size(), 5u);
    for (Connectivity c : kConnectivities) {
        const Mask kept = selectComponents(r, ComponentChoice::bySeeds(seeds, c));
        const Mask removed = selectComponents(r, ComponentChoice::removingSeeds(seeds, c));
        EXPECT_EQ(kept.count() + removed.count(), r.count());
        for (int64_t i = 0; i < r.wordCount(); ++i) {
            EXPECT_EQ(kept.words()[i] & removed.words()[i], 0u);
            EXPECT_EQ(kept.words()[i] | removed.words()[i], r.words()[i]);
        }
    }
    // World seeds too (voxel (10, 5, 5) at 105, 202.5, -40 mm).
    Geometry g;
    g.spacing = {0.5, 0.5, 2.0};
    g.origin = {100, 200, -50};
    Mask w = m;
    w.geometry() = g;
    ComponentChoice byWorld = ComponentChoice::removingSeeds({});
    byWorld.worldSeeds = {{105.2, 202.4, -40.3}};
    const Mask noSecond = selectComponents(w, byWorld);
    EXPECT_EQ(noSecond.count(), 6);
    EXPECT_FALSE(noSecond.get(10, 5, 5));
    EXPECT_EQ(noSecond.geometry(), g);
}

TEST(SelectComponents, RemoveSeedsValidatesSeeds) {
    Mask m({8, 8, 8});
    m.set(1, 1, 1, true);
    try {
        selectComponents(m, ComponentChoice::removingSeeds({{2, 1, 1}}));
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("(2, 1, 1)"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("background"), std::string::npos) << e.what();
    }
    EXPECT_THROW(selectComponents(m, ComponentChoice::removingSeeds({{1, 1, 8}})), InputError);
    EXPECT_THROW(selectComponents(m, ComponentChoice::removingSeeds({{-1, 0, 0}})), InputError);
    EXPECT_THROW(selectComponents(m, ComponentChoice::removingSeeds({})), InputError);
    const ComponentChoice c = ComponentChoice::removingSeeds({{1, 1, 1}}, Connectivity::Face6);
    EXPECT_EQ(c.mode, ComponentChoice::Mode::RemoveSeeds);
    EXPECT_EQ(c.connectivity, Connectivity::Face6);
}
