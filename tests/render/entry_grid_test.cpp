// EntryGrid against the grids the atlas may hold: an unpruned tree with empty leaves outside the
// active box (a heap overflow once), and lookups that match the Mask bit for bit. Its fast paths
// against plain evaluations from voxel(): the gathered blocks, the kernels smoothed() and
// filteredGradient() sum, the cells the crossing searches use and the march's dual-brick views,
// at random points and on brick faces, near full tiles and single voxels.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "atlas/core/mask_grid.h"
#include "render/entry_grid.h"
#include "support/mask_support.h"

namespace cryoatlas::render {
namespace {

TEST(EntryGrid, EmptyLeavesOutsideTheActiveBoxAreIgnored) {
    initializeOpenVdb();
    openvdb::MaskGrid grid;
    auto acc = grid.getAccessor();
    acc.setValueOn(openvdb::Coord(10, 10, 10));
    acc.touchLeaf(openvdb::Coord(200, 200, 200));  // an empty leaf far outside
    ASSERT_EQ(grid.tree().leafCount(), 2u);
    const EntryGrid g(grid, Dims{256, 256, 256}, Geometry{});
    EXPECT_TRUE(g.voxel(10, 10, 10));
    EXPECT_FALSE(g.voxel(200, 200, 200));
    EXPECT_EQ(g.leafCount(), 1);
    EXPECT_DOUBLE_EQ(g.interpolated(glm::dvec3(10.0)), 1.0);
}

TEST(EntryGrid, LookupsMatchTheMask) {
    Mask m(Dims{70, 45, 33});
    test::paintSphere(m, glm::dvec3(30.0, 20.0, 15.0), 12.0);
    m.set(69, 44, 32, true);  // a corner voxel in a partial brick
    const EntryGrid g(*gridFromMask(m), m.dims(), m.geometry());
    int64_t mismatches = 0;
    for (int64_t z = -1; z <= m.dim(2); ++z)
        for (int64_t y = -1; y <= m.dim(1); ++y)
            for (int64_t x = -1; x <= m.dim(0); ++x)
                mismatches += g.voxel(x, y, z) != (m.contains(x, y, z) && m.get(x, y, z));
    EXPECT_EQ(mismatches, 0);
}

/// A ball large enough for full tiles, a shell, scattered single voxels and a voxel at a corner.
struct Fixture {
    Mask mask{Dims{70, 64, 60}};
    std::unique_ptr<EntryGrid> grid;
    Fixture() {
        test::paintSphere(mask, glm::dvec3(33.0, 30.0, 28.0), 22.0);
        std::mt19937 rng(3);
        std::uniform_int_distribution<int> x(0, 69), y(0, 63), z(0, 59);
        for (int i = 0; i < 400; ++i) mask.set(x(rng), y(rng), z(rng), true);
        mask.set(69, 63, 59, true);
        grid = std::make_unique<EntryGrid>(*gridFromMask(mask), mask.dims(), mask.geometry());
    }
};

const Fixture& fixture() {
    static const Fixture f;
    return f;
}

/// The trilinear interpolation of voxel() at p, plainly.
double plainInterpolated(const EntryGrid& g, const glm::dvec3& p) {
    const double x0 = std::floor(p.x), y0 = std::floor(p.y), z0 = std::floor(p.z);
    double sum = 0.0;
    for (int c = 0; c < 8; ++c) {
        const int dx = c >> 2, dy = (c >> 1) & 1, dz = c & 1;
        const double w = (dx ? p.x - x0 : 1.0 - (p.x - x0)) * (dy ? p.y - y0 : 1.0 - (p.y - y0)) *
                         (dz ? p.z - z0 : 1.0 - (p.z - z0));
        sum += w * double(g.voxel(int64_t(x0) + dx, int64_t(y0) + dy, int64_t(z0) + dz));
    }
    return sum;
}

/// smoothed() as its definition says: the mean of the interpolated mask at the 8 points p +- h.
double plainSmoothed(const EntryGrid& g, const glm::dvec3& p, double h) {
    double sum = 0.0;
    for (int c = 0; c < 8; ++c)
        sum += plainInterpolated(g, p + glm::dvec3(c & 4 ? h : -h, c & 2 ? h : -h, c & 1 ? h : -h));
    return sum / 8.0;
}

/// Random points, a third of them on brick faces (x, y or z a multiple of 8, or just below one).
std::vector<glm::dvec3> points(int n) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> x(-2.0, 72.0), y(-2.0, 66.0), z(-2.0, 62.0);
    std::uniform_int_distribution<int> face(0, 8), axis(0, 2);
    std::vector<glm::dvec3> out;
    for (int i = 0; i < n; ++i) {
        glm::dvec3 p(x(rng), y(rng), z(rng));
        if (i % 3 == 0) {
            const int a = axis(rng);
            p[a] = 8.0 * face(rng) - (i % 2 ? 1e-9 : 0.0);
        }
        out.push_back(p);
    }
    return out;
}

TEST(EntryGridKernels, GatheredBlocksAreTheVoxels) {
    const EntryGrid& g = *fixture().grid;
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> x(-10, 75), n(1, 8);
    int64_t wrong = 0;
    for (int i = 0; i < 3000; ++i) {
        const int64_t x0 = x(rng), y0 = x(rng), z0 = x(rng);
        const int nx = n(rng), ny = n(rng), nz = n(rng);
        EntryGrid::Block b;
        g.gather(x0, y0, z0, nx, ny, nz, b);
        for (int a = 0; a < nx; ++a)
            for (int c = 0; c < ny; ++c) {
                wrong += (b.rows[a][c] >> nz) != 0;
                for (int k = 0; k < nz; ++k)
                    wrong += b.bit(x0 + a, y0 + c, z0 + k) != g.voxel(x0 + a, y0 + c, z0 + k);
            }
    }
    EXPECT_EQ(wrong, 0);
}

TEST(EntryGridKernels, SmoothedIsItsDefinitionAndTheGradientItsDifferencesBitForBit) {
    const EntryGrid& g = *fixture().grid;
    int64_t wrong = 0, partial = 0;
    for (const glm::dvec3& p : points(4000)) {
        for (double h : {0.0, 0.25, 0.5, 0.75, 1.0}) {
            const double s = g.smoothed(p, h);
            partial += s > 0.0 && s < 1.0;
            // The same value summed another way: equal up to rounding.
            wrong += std::abs(s - plainSmoothed(g, p, h)) > 1e-12;
        }
        const double h = EntryGrid::kGradientHalfWidth;
        const glm::dvec3 grad = g.filteredGradient(p);
        for (int a = 0; a < 3; ++a) {
            glm::dvec3 e(0.0);
            e[a] = 1.0;
            wrong += grad[a] != 0.5 * (g.smoothed(p + e, h) - g.smoothed(p - e, h));
        }
    }
    EXPECT_EQ(wrong, 0);
    EXPECT_GT(partial, 1000);  // of 20,000: the points probe the surface, not only empty space
}

TEST(EntryGridKernels, CellsGiveTheFieldsTheySpeedUp) {
    const EntryGrid& g = *fixture().grid;
    int64_t wrong = 0, shared = 0;
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> near(-0.4, 0.4);
    for (const glm::dvec3& p : points(4000)) {
        const EntryGrid::Cell ic = g.interpolatedCell(p), fc = g.filteredCell(p);
        wrong += !ic.contains(p) || !fc.contains(p);
        wrong += ic.value(p) != g.interpolated(p);
        wrong += std::abs(g.interpolated(p) - plainInterpolated(g, p)) > 1e-12;
        wrong += std::abs(fc.value(p) - g.smoothed(p, 0.5)) > 1e-15;
        wrong += fc.value(p) != g.filtered(p);
        // Other points: the cell contains them exactly when they have its floor.
        const glm::dvec3 q = p + glm::dvec3(near(rng), near(rng), near(rng));
        const bool in = std::floor(q.x) == double(ic.i0[0]) && std::floor(q.y) == double(ic.i0[1]) &&
                        std::floor(q.z) == double(ic.i0[2]);
        wrong += ic.contains(q) != in;
        if (ic.contains(q)) {
            ++shared;
            wrong += ic.value(q) != g.interpolated(q);
        }
        if (fc.contains(q)) wrong += std::abs(fc.value(q) - g.smoothed(q, 0.5)) > 1e-15;
    }
    EXPECT_EQ(wrong, 0);
    EXPECT_GT(shared, 100);
}

TEST(EntryGridKernels, DualViewsGiveTheInterpolatedMask) {
    const EntryGrid& g = *fixture().grid;
    int64_t wrong = 0, checked = 0;
    for (const glm::dvec3& p : points(20000)) {
        const int64_t b[3] = {int64_t(std::floor(p.x / 8.0)), int64_t(std::floor(p.y / 8.0)),
                              int64_t(std::floor(p.z / 8.0))};
        const EntryGrid::DualView v = g.dualView(b[0], b[1], b[2]);
        // Its own dual brick, and a neighbour's (the far-side fallback).
        wrong += g.interpolatedIn(v, p) != g.interpolated(p);
        const EntryGrid::DualView other = g.dualView(b[0] + 1, b[1], b[2]);
        wrong += g.interpolatedIn(other, p) != g.interpolated(p);
        checked += g.dualOccupied(b[0], b[1], b[2]);
    }
    EXPECT_EQ(wrong, 0);
    EXPECT_GT(checked, 5000);
}

}  // namespace
}  // namespace cryoatlas::render
