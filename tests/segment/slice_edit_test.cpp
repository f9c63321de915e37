// Polygon rasterisation and slice edits: the centre-inside, even-odd, half-open rule on exact
// shapes, shared edges, concave and self-intersecting outlines, clipping, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "atlas/core/error.h"
#include "segment/slice_edit.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

using Polygon = std::vector<glm::dvec2>;

// The rule stated per voxel, independently of the scanline code: the centre is inside iff an odd
// number of edges that cross its row (half-open in y) cross it strictly to its right.
bool centreInside(const Polygon& p, double x, double y) {
    int crossings = 0;
    for (size_t i = 0; i < p.size(); ++i) {
        glm::dvec2 a = p[i], b = p[(i + 1) % p.size()];
        if (a.y == b.y) continue;
        if (a.y > b.y) std::swap(a, b);
        if (!(a.y <= y && y < b.y)) continue;
        const double c = a.x + ((y - a.y) * (b.x - a.x)) / (b.y - a.y);
        if (c > x) ++crossings;
    }
    return crossings % 2 == 1;
}

std::vector<std::vector<bool>> raster(const std::vector<Span>& spans, int64_t w, int64_t h) {
    std::vector<std::vector<bool>> r(size_t(h), std::vector<bool>(size_t(w), false));
    for (const Span& s : spans)
        for (int64_t x = s.x0; x < s.x1; ++x) r[size_t(s.y)][size_t(x)] = true;
    return r;
}

int64_t area(const std::vector<Span>& spans) {
    int64_t n = 0;
    for (const Span& s : spans) n += s.x1 - s.x0;
    return n;
}

void expectMatchesRule(const Polygon& p, int64_t w, int64_t h) {
    const std::vector<Span> spans = polygonSpans(p, w, h);
    for (size_t i = 1; i < spans.size(); ++i) {  // sorted, non-empty, disjoint
        EXPECT_LT(spans[i].x0, spans[i].x1);
        EXPECT_TRUE(spans[i - 1].y < spans[i].y ||
                    (spans[i - 1].y == spans[i].y && spans[i - 1].x1 < spans[i].x0));
    }
    const auto r = raster(spans, w, h);
    for (int64_t y = 0; y < h; ++y)
        for (int64_t x = 0; x < w; ++x)
            EXPECT_EQ(r[size_t(y)][size_t(x)], centreInside(p, double(x), double(y)))
                << "voxel " << x << "," << y;
}

}  // namespace

TEST(PolygonSpans, AxisAlignedSquareIsHalfOpen) {
    // Centres on the left and top edges are in; on the right and bottom edges out.
    const std::vector<Span> spans = polygonSpans({{0, 0}, {4, 0}, {4, 3}, {0, 3}}, 10, 10);
    EXPECT_EQ(spans, (std::vector<Span>{{0, 0, 4}, {1, 0, 4}, {2, 0, 4}}));
    // The same square traversed the other way round gives the same voxels.
    EXPECT_EQ(polygonSpans({{0, 3}, {4, 3}, {4, 0}, {0, 0}}, 10, 10), spans);
}

TEST(PolygonSpans, FractionalVertices) {
    const std::vector<Span> spans =
        polygonSpans({{0.5, 0.5}, {3.5, 0.5}, {3.5, 2.5}, {0.5, 2.5}}, 10, 10);
    EXPECT_EQ(spans, (std::vector<Span>{{1, 1, 4}, {2, 1, 4}}));
    // A polygon that contains no voxel centre.
    EXPECT_TRUE(polygonSpans({{0.1, 0.1}, {0.9, 0.1}, {0.9, 0.9}}, 10, 10).empty());
}

TEST(PolygonSpans, DiamondWithVerticesOnCentres) {
    // Area 8; the top and right vertices are out, the left vertex in (half-open rule).
    const Polygon diamond{{2, 0}, {4, 2}, {2, 4}, {0, 2}};
    const std::vector<Span> spans = polygonSpans(diamond, 10, 10);
    EXPECT_EQ(area(spans), 8);
    EXPECT_EQ(spans, (std::vector<Span>{{1, 1, 3}, {2, 0, 4}, {3, 1, 3}}));
    expectMatchesRule(diamond, 10, 10);
}

TEST(PolygonSpans, SharedEdgesPartitionTheVoxels) {
    // A quadrilateral cut along a slanted diagonal, the two halves traversing it in opposite
    // directions: every voxel of the whole is in exactly one half.
    const glm::dvec2 a{1.3, 0.7}, b{17.9, 2.2}, c{15.1, 13.6}, d{0.4, 11.1};
    const auto whole = raster(polygonSpans({a, b, c, d}, 20, 16), 20, 16);
    const auto left = raster(polygonSpans({a, c, d}, 20, 16), 20, 16);
    const auto right = raster(polygonSpans({c, a, b}, 20, 16), 20, 16);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 20; ++x) {
            EXPECT_EQ(int(left[y][x]) + int(right[y][x]), int(whole[y][x])) << x << "," << y;
        }
    // With the diagonal passing exactly through voxel centres.
    const auto w2 = raster(polygonSpans({{0, 0}, {8, 0}, {8, 8}, {0, 8}}, 10, 10), 10, 10);
    const auto l2 = raster(polygonSpans({{0, 0}, {8, 8}, {0, 8}}, 10, 10), 10, 10);
    const auto r2 = raster(polygonSpans({{8, 8}, {0, 0}, {8, 0}}, 10, 10), 10, 10);
    for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 10; ++x) EXPECT_EQ(int(l2[y][x]) + int(r2[y][x]), int(w2[y][x]));
}

TEST(PolygonSpans, ConcaveAndSelfIntersecting) {
    // An L shape: 6x6 minus its upper-right 3x3 quadrant.
    const Polygon ell{{0, 0}, {3, 0}, {3, 3}, {6, 3}, {6, 6}, {0, 6}};
    EXPECT_EQ(area(polygonSpans(ell, 10, 10)), 27);
    expectMatchesRule(ell, 10, 10);
    // A bow tie (two triangles meeting at a point) and a pentagram whose centre is outside under
    // the even-odd rule.
    const Polygon bowTie{{0, 0}, {10, 10}, {10, 0}, {0, 10}};
    expectMatchesRule(bowTie, 12, 12);
    Polygon star;
    for (int i = 0; i < 5; ++i) {
        const double t = 2 * M_PI * (2 * i) / 5 + 0.1;
        star.push_back({20 + 15 * std::cos(t), 20 + 15 * std::sin(t)});
    }
    expectMatchesRule(star, 40, 40);
    const auto r = raster(polygonSpans(star, 40, 40), 40, 40);
    EXPECT_FALSE(r[20][20]);  // the inner pentagon is wound twice
    EXPECT_TRUE(r[21][32]);   // inside the tip at angle 0.1, 12 voxels out
}

TEST(PolygonSpans, RandomPolygonsFollowTheRule) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-5, 35);
    std::uniform_int_distribution<int> n(3, 12);
    for (int k = 0; k < 200; ++k) {
        Polygon p(size_t(n(rng)));
        for (auto& v : p) v = {u(rng), u(rng)};
        if (k % 3 == 0)
            for (auto& v : p) v = glm::round(v);  // vertices on centres: ties everywhere
        expectMatchesRule(p, 30, 30);
    }
}

TEST(PolygonSpans, ClipsToTheSlice) {
    const std::vector<Span> spans = polygonSpans({{-5, -5}, {100, -5}, {100, 2}, {-5, 2}}, 7, 4);
    EXPECT_EQ(spans, (std::vector<Span>{{0, 0, 7}, {1, 0, 7}}));
    EXPECT_EQ(area(polygonSpans({{-1e12, -1e12}, {1e12, -1e12}, {0, 1e12}}, 5, 5)), 25);
    EXPECT_TRUE(polygonSpans({{-10, -10}, {-1, -10}, {-1, -1}}, 5, 5).empty());
    EXPECT_TRUE(polygonSpans({{0, 0}, {3, 0}, {0, 3}}, 0, 5).empty());
}

TEST(PolygonSpans, BadPolygonsThrow) {
    EXPECT_THROW(polygonSpans({{0, 0}, {1, 1}}, 5, 5), InputError);
    EXPECT_THROW(polygonSpans({}, 5, 5), InputError);
    EXPECT_THROW(polygonSpans({{0, 0}, {1, std::nan("")}, {2, 0}}, 5, 5), InputError);
    EXPECT_THROW(polygonSpans({{0, 0}, {INFINITY, 1}, {2, 0}}, 5, 5), InputError);
    EXPECT_THROW(polygonSpans({{0, 0}, {1, 1}, {2, 0}}, -1, 5), InputError);
    EXPECT_THROW(polygonSpans({{0, 0}, {1e300, 1}, {2, 0}}, 5, 5), InputError);
    try {
        polygonSpans({{0, 0}, {1, 1}, {-INFINITY, 0}}, 5, 5);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("vertex 2"), std::string::npos) << e.what();
    }
}

TEST(SliceEdit, AddAndRemoveTouchOnlyTheirSlice) {
    Mask m({65, 10, 4});
    applySliceEdit(m, {2, EditMode::Add, {{-3, 1}, {100, 1}, {100, 4}, {-3, 4}}});
    EXPECT_EQ(m.count(), 65 * 3);
    EXPECT_TRUE(m.get(64, 3, 2));
    EXPECT_FALSE(m.get(0, 3, 1));
    EXPECT_EQ(m.row(3, 2)[1] & ~m.lastWordMask(), 0u);  // padding untouched
    applySliceEdit(m, {2, EditMode::Remove, {{10, 0}, {20, 0}, {20, 10}, {10, 10}}});
    EXPECT_EQ(m.count(), 55 * 3);
    EXPECT_FALSE(m.get(15, 2, 2));
    EXPECT_TRUE(m.get(20, 2, 2));
    EXPECT_TRUE(m.get(9, 2, 2));
}

TEST(SliceEdit, EditsApplyInOrderAndMatchSpans) {
    Mask m({40, 30, 3});
    const Polygon tri{{2.5, 1}, {37, 12.2}, {8, 28.9}};
    const Mask added = applySliceEdits(m, {{1, EditMode::Add, tri}});
    int64_t expected = 0;
    for (const Span& s : polygonSpans(tri, 40, 30)) expected += s.x1 - s.x0;
    EXPECT_EQ(added.count(), expected);
    for (int64_t y = 0; y < 30; ++y)
        for (int64_t x = 0; x < 40; ++x)
            EXPECT_EQ(added.get(x, y, 1), centreInside(tri, double(x), double(y)));
    const Mask removed = applySliceEdits(m, {{1, EditMode::Add, tri}, {1, EditMode::Remove, tri}});
    EXPECT_EQ(removed.count(), 0);
    EXPECT_EQ(applySliceEdits(m, {{1, EditMode::Remove, tri}, {1, EditMode::Add, tri}}).count(),
              expected);
}

TEST(SliceEdit, BadEditsThrowAndChangeNothing) {
    Mask m({10, 10, 3});
    m.set(1, 1, 1, true);
    try {
        applySliceEdit(m, {3, EditMode::Add, {{0, 0}, {5, 0}, {5, 5}}});
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("z = 3"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("0 <= z < 3"), std::string::npos) << e.what();
    }
    EXPECT_THROW(applySliceEdit(m, {-1, EditMode::Add, {{0, 0}, {5, 0}, {5, 5}}}), InputError);
    EXPECT_THROW(applySliceEdit(m, {0, EditMode::Add, {{0, 0}, {5, 0}}}), InputError);
    // A later bad edit rejects the whole list before any is applied.
    EXPECT_THROW(applySliceEdits(m, {{0, EditMode::Add, {{0, 0}, {5, 0}, {5, 5}}},
                                     {0, EditMode::Add, {{0, 0}, {5, NAN}, {5, 5}}}}),
                 InputError);
    EXPECT_EQ(m.count(), 1);
}
