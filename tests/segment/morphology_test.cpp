// Morphology against exact expectations (boxes, balls, one-voxel objects, the border) and against
// a naive per-voxel reference on random masks of awkward sizes.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <random>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/mask_test_support.h"
#include "segment/components.h"
#include "segment/morphology.h"
#include "segment/structuring_element.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

// A union of random balls: structure that survives erosion, unlike white noise.
Mask blobMask(const Dims& dims, int blobs, double maxRadius, uint64_t seed) {
    Mask m(dims);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (int b = 0; b < blobs; ++b) {
        const double cx = u(rng) * double(dims[0]), cy = u(rng) * double(dims[1]),
                     cz = u(rng) * double(dims[2]), r = 1 + u(rng) * (maxRadius - 1);
        paintSphere(m, {cx, cy, cz}, r);
    }
    return m;
}

Mask boxMask(const Dims& dims, const Dims& lo, const Dims& hi) {
    Mask m(dims);
    for (int64_t z = lo[2]; z < hi[2]; ++z)
        for (int64_t y = lo[1]; y < hi[1]; ++y)
            for (int64_t x = lo[0]; x < hi[0]; ++x) m.set(x, y, z, true);
    return m;
}

// Every offset of the element, from the membership predicate alone; |d| < limit per axis.
std::vector<Dims> offsetsOf(const StructuringElement& e, const glm::dvec3& spacing,
                            const Dims& limit = {1 << 20, 1 << 20, 1 << 20}) {
    int64_t r[3];
    for (int a = 0; a < 3; ++a)
        r[a] = std::min(int64_t(e.radius / (e.unit == RadiusUnit::Voxels ? 1.0 : spacing[a])) + 2,
                        limit[a] - 1);
    std::vector<Dims> out;
    for (int64_t dz = -r[2]; dz <= r[2]; ++dz)
        for (int64_t dy = -r[1]; dy <= r[1]; ++dy)
            for (int64_t dx = -r[0]; dx <= r[0]; ++dx)
                if (elementContains(e, spacing, dx, dy, dz)) out.push_back({dx, dy, dz});
    return out;
}

// The definition, voxel by voxel: dilation ORs over in-volume offsets, erosion ANDs over them.
Mask naiveMorph(const Mask& m, const StructuringElement& e, bool dilate) {
    const std::vector<Dims> offsets = offsetsOf(e, m.geometry().spacing, m.dims());
    Mask out(m.dims(), m.geometry());
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x) {
                bool v = !dilate;
                for (const Dims& d : offsets) {
                    const int64_t xx = x + d[0], yy = y + d[1], zz = z + d[2];
                    if (!m.contains(xx, yy, zz)) continue;
                    if (dilate && m.get(xx, yy, zz)) {
                        v = true;
                        break;
                    }
                    if (!dilate && !m.get(xx, yy, zz)) {
                        v = false;
                        break;
                    }
                }
                if (v) out.set(x, y, z, true);
            }
    return out;
}

bool paddingIsZero(const Mask& m) {
    const uint64_t pad = ~m.lastWordMask();
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            if (m.wordsPerRow() && (m.row(y, z)[m.wordsPerRow() - 1] & pad)) return false;
    return true;
}

// Voxels set in a but not in b.
int64_t voxelsNotIn(const Mask& a, const Mask& b) {
    int64_t n = 0;
    for (int64_t i = 0; i < a.wordCount(); ++i) n += std::popcount(a.words()[i] & ~b.words()[i]);
    return n;
}

Mask singleVoxel(const Dims& dims, const Dims& p, const Geometry& g = {}) {
    Mask m(dims, g);
    m.set(p[0], p[1], p[2], true);
    return m;
}

const ElementShape kShapes[] = {ElementShape::Face6, ElementShape::FaceEdge18, ElementShape::Full26,
                                ElementShape::Ball};

}  // namespace

TEST(StructuringElement, UnitElementsHaveTheirNeighbourCounts) {
    const glm::dvec3 s(1.0);
    EXPECT_EQ(resolveElement(StructuringElement::face6(1), s).voxelCount(), 7);
    EXPECT_EQ(resolveElement(StructuringElement::faceEdge18(1), s).voxelCount(), 19);
    EXPECT_EQ(resolveElement(StructuringElement::full26(1), s).voxelCount(), 27);
    EXPECT_EQ(resolveElement(StructuringElement::ball(1), s).voxelCount(), 7);
    for (ElementShape shape : kShapes)
        EXPECT_EQ(resolveElement({shape, 0.0, RadiusUnit::Voxels}, s).voxelCount(), 1);
    EXPECT_EQ(resolveElement(StructuringElement::full26(2), s).voxelCount(), 125);
    EXPECT_EQ(resolveElement(StructuringElement::face6(2), s).voxelCount(), 25);
}

TEST(StructuringElement, RunsMatchTheMembershipPredicate) {
    const glm::dvec3 spacings[] = {{1, 1, 1}, {0.33, 0.33, 1.0}, {0.7, 1.3, 2.9}};
    for (ElementShape shape : kShapes)
        for (double r : {0.0, 0.5, 1.0, 1.5, 2.0, 2.99, 3.0, 4.2})
            for (RadiusUnit unit : {RadiusUnit::Voxels, RadiusUnit::Millimetres})
                for (const glm::dvec3& s : spacings) {
                    const StructuringElement e{shape, r, unit};
                    const ElementRuns runs = resolveElement(e, s);
                    std::vector<Dims> fromRuns;
                    for (const ElementRun& run : runs.runs)
                        for (int64_t dx = -run.halfWidth; dx <= run.halfWidth; ++dx)
                            fromRuns.push_back({dx, run.dy, run.dz});
                    std::vector<Dims> expected = offsetsOf(e, s);
                    std::sort(fromRuns.begin(), fromRuns.end());
                    std::sort(expected.begin(), expected.end());
                    EXPECT_EQ(fromRuns, expected) << describe(e);
                }
}

TEST(StructuringElement, IntegerRadiusIsIteratedUnitElement) {
    const Dims dims{15, 15, 15};
    for (ElementShape shape : {ElementShape::Face6, ElementShape::FaceEdge18, ElementShape::Full26})
        for (int r = 1; r <= 4; ++r) {
            Mask iterated = singleVoxel(dims, {7, 7, 7});
            for (int i = 0; i < r; ++i)
                iterated = dilateMask(iterated, {shape, 1.0, RadiusUnit::Voxels});
            const Mask once =
                dilateMask(singleVoxel(dims, {7, 7, 7}), {shape, double(r), RadiusUnit::Voxels});
            EXPECT_TRUE(once.sameBits(iterated)) << elementShapeName(shape) << " r=" << r;
        }
}

TEST(StructuringElement, MillimetreRadiusOnExactMultiplesOfSpacing) {
    // 3 * 0.33 mm = 0.99 mm: the third voxel along x lies exactly on the surface and is kept.
    const ElementRuns runs =
        resolveElement(StructuringElement::ball(0.99, RadiusUnit::Millimetres), {0.33, 0.33, 1});
    EXPECT_EQ(runs.extent[0], 3);
    EXPECT_EQ(runs.extent[1], 3);
    EXPECT_EQ(runs.extent[2], 0);
}

TEST(StructuringElement, BadParametersThrow) {
    EXPECT_THROW(resolveElement(StructuringElement::ball(-1), {1, 1, 1}), InputError);
    EXPECT_THROW(resolveElement(StructuringElement::ball(std::nan("")), {1, 1, 1}), InputError);
    EXPECT_THROW(resolveElement(StructuringElement::ball(INFINITY), {1, 1, 1}), InputError);
    EXPECT_THROW(resolveElement(StructuringElement::ball(1, RadiusUnit::Millimetres), {1, 0, 1}),
                 InputError);
    EXPECT_THROW(resolveElement(StructuringElement::ball(1e6), {1, 1, 1}), InputError);
    EXPECT_THROW(elementShapeFromName("cube"), InputError);
    EXPECT_EQ(elementShapeFromName("faceedge18"), ElementShape::FaceEdge18);
    EXPECT_THROW(morphologyOpFromName("thin"), InputError);
    EXPECT_THROW(dilateMask(Mask({4, 4, 4}), StructuringElement::ball(-2)), InputError);
    EXPECT_THROW(erodeMask(Mask({4, 4, 4}), StructuringElement::face6(NAN)), InputError);
    // An element of more than 2^17 x-runs in the volume is refused rather than run for minutes.
    EXPECT_THROW(dilateMask(Mask({5, 700, 700}), StructuringElement::ball(300)), InputError);
    EXPECT_NO_THROW(dilateMask(Mask({5, 50, 50}), StructuringElement::full26(300)));
}

TEST(Morphology, ErodingABoxByFace6ShrinksEachSideByOne) {
    const Dims dims{70, 40, 20};
    const Mask box = boxMask(dims, {10, 5, 3}, {30, 20, 12});
    for (ElementShape shape : kShapes) {
        const Mask eroded = erodeMask(box, {shape, 1.0, RadiusUnit::Voxels});
        EXPECT_TRUE(eroded.sameBits(boxMask(dims, {11, 6, 4}, {29, 19, 11})))
            << elementShapeName(shape);
    }
    // Radius 2 of the box element: 2 voxels per side.
    EXPECT_TRUE(erodeMask(box, StructuringElement::full26(2))
                    .sameBits(boxMask(dims, {12, 7, 5}, {28, 18, 10})));
    // Dilating the box by the 26-element grows it by one voxel per side.
    EXPECT_TRUE(dilateMask(box, StructuringElement::full26(1))
                    .sameBits(boxMask(dims, {9, 4, 2}, {31, 21, 13})));
}

TEST(Morphology, DilatingOneVoxelByABallGivesTheBallsVoxelCount) {
    for (double r : {1.0, 2.0, 2.5, 3.0, 4.0, 6.0, 7.5}) {
        const int64_t n = 2 * int64_t(r) + 5;
        const int64_t c = n / 2;
        int64_t expected = 0;
        for (int64_t dz = -c; dz <= c; ++dz)
            for (int64_t dy = -c; dy <= c; ++dy)
                for (int64_t dx = -c; dx <= c; ++dx)
                    expected += double(dx * dx + dy * dy + dz * dz) <= r * r;
        const Mask ball =
            dilateMask(singleVoxel({n, n, n}, {c, c, c}), StructuringElement::ball(r));
        EXPECT_EQ(ball.count(), expected) << "r=" << r;
        EXPECT_TRUE(ball.sameBits(
            naiveMorph(singleVoxel({n, n, n}, {c, c, c}), StructuringElement::ball(r), true)));
    }
}

TEST(Morphology, AnisotropicMillimetreBallIsAnEllipsoidInVoxels) {
    Geometry g;
    g.spacing = {0.33, 0.33, 1.0};  // the Visible Human male
    const double r = 2.0;           // mm: 6 voxels along x and y, 2 along z
    const Dims dims{21, 21, 9};
    const Mask one = singleVoxel(dims, {10, 10, 4}, g);
    const Mask ball = dilateMask(one, StructuringElement::ball(r, RadiusUnit::Millimetres));
    int64_t expected = 0;
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x) {
                const double dx = double(x - 10) * 0.33, dy = double(y - 10) * 0.33,
                             dz = double(z - 4) * 1.0;
                const bool in = dx * dx + dy * dy + dz * dz <= r * r * (1 + 1e-9);
                expected += in;
                EXPECT_EQ(ball.get(x, y, z), in) << x << "," << y << "," << z;
            }
    EXPECT_EQ(ball.count(), expected);
    EXPECT_TRUE(ball.get(16, 10, 4));   // 6 * 0.33 = 1.98 mm
    EXPECT_FALSE(ball.get(17, 10, 4));  // 2.31 mm
    EXPECT_TRUE(ball.get(10, 10, 6));   // 2 mm along z, on the surface
    EXPECT_FALSE(ball.get(10, 10, 7));
    // The same radius in voxels is a sphere, ignoring the spacing.
    EXPECT_EQ(dilateMask(one, StructuringElement::ball(2.0)).count(), 33);
}

TEST(Morphology, OpeningRemovesAThinBridgeBetweenTwoSpheres) {
    const Dims dims{48, 24, 24};
    Mask m(dims);
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x) {
                const double dy = double(y) - 12, dz = double(z) - 12;
                const double d1 = double(x) - 12, d2 = double(x) - 36;
                if (d1 * d1 + dy * dy + dz * dz <= 36 || d2 * d2 + dy * dy + dz * dz <= 36)
                    m.set(x, y, z, true);
            }
    for (int64_t x = 12; x <= 36; ++x) m.set(x, 12, 12, true);  // a one-voxel-thick bridge
    EXPECT_EQ(componentSizes(m, Connectivity::Full26).size(), 1u);
    for (ElementShape shape : kShapes) {
        const Mask opened = openMask(m, {shape, 1.0, RadiusUnit::Voxels});
        const std::vector<int64_t> sizes = componentSizes(opened, Connectivity::Full26);
        ASSERT_EQ(sizes.size(), 2u) << elementShapeName(shape);
        EXPECT_EQ(sizes[0], sizes[1]);
        EXPECT_FALSE(opened.get(24, 12, 12));
        EXPECT_TRUE(opened.get(12, 12, 12));
    }
}

TEST(Morphology, ClosingFillsAOneVoxelHole) {
    const Dims dims{20, 20, 20};
    const Mask box = boxMask(dims, {4, 4, 4}, {15, 15, 15});
    Mask holed = box;
    holed.set(9, 9, 9, false);
    for (ElementShape shape : kShapes)
        EXPECT_TRUE(closeMask(holed, {shape, 1.0, RadiusUnit::Voxels}).sameBits(box))
            << elementShapeName(shape);
}

TEST(Morphology, RadiusZeroIsTheIdentity) {
    const Mask m = randomMask({37, 11, 9}, 0.4, 3);
    for (ElementShape shape : kShapes)
        for (MorphologyOp op :
             {MorphologyOp::Erode, MorphologyOp::Dilate, MorphologyOp::Open, MorphologyOp::Close})
            EXPECT_TRUE(applyMorphology(m, op, {shape, 0.0, RadiusUnit::Voxels}).sameBits(m));
    // Below one voxel in mm is also the identity.
    Geometry g;
    g.spacing = {0.5, 0.5, 0.5};
    Mask mg = m;
    mg.geometry() = g;
    EXPECT_TRUE(
        dilateMask(mg, StructuringElement::ball(0.49, RadiusUnit::Millimetres)).sameBits(m));
}

TEST(Morphology, EmptyMasks) {
    for (const Dims& d : {Dims{0, 0, 0}, Dims{0, 5, 5}, Dims{5, 0, 5}, Dims{5, 5, 0}}) {
        const Mask m(d);
        EXPECT_EQ(dilateMask(m, StructuringElement::ball(2)).dims(), d);
        EXPECT_EQ(erodeMask(m, StructuringElement::ball(2)).dims(), d);
    }
    const Mask zero({65, 7, 5});
    for (ElementShape shape : kShapes) {
        EXPECT_EQ(dilateMask(zero, {shape, 2.0, RadiusUnit::Voxels}).count(), 0);
        EXPECT_EQ(erodeMask(zero, {shape, 2.0, RadiusUnit::Voxels}).count(), 0);
        EXPECT_EQ(closeMask(zero, {shape, 2.0, RadiusUnit::Voxels}).count(), 0);
    }
}

TEST(Morphology, OneVoxelObjects) {
    const Dims dims{9, 9, 9};
    for (ElementShape shape : kShapes) {
        const StructuringElement e{shape, 1.0, RadiusUnit::Voxels};
        EXPECT_EQ(erodeMask(singleVoxel(dims, {4, 4, 4}), e).count(), 0);
        EXPECT_EQ(openMask(singleVoxel(dims, {4, 4, 4}), e).count(), 0);
        EXPECT_TRUE(
            closeMask(singleVoxel(dims, {4, 4, 4}), e).sameBits(singleVoxel(dims, {4, 4, 4})));
        EXPECT_EQ(dilateMask(singleVoxel(dims, {4, 4, 4}), e).count(),
                  resolveElement(e, {1, 1, 1}).voxelCount());
        // In a corner, the element is clipped by the volume.
        const Mask corner = dilateMask(singleVoxel(dims, {0, 0, 0}), e);
        EXPECT_TRUE(corner.sameBits(naiveMorph(singleVoxel(dims, {0, 0, 0}), e, true)));
    }
    EXPECT_EQ(dilateMask(singleVoxel(dims, {0, 0, 0}), StructuringElement::full26(1)).count(), 8);
}

TEST(Morphology, TheVolumeBorderDoesNotErode) {
    // A box cut by the x = 0, y = 0 and z = max faces keeps those faces; its inner faces erode.
    const Dims dims{70, 30, 20};
    const Mask box = boxMask(dims, {0, 0, 5}, {40, 20, 20});
    EXPECT_TRUE(erodeMask(box, StructuringElement::face6(1))
                    .sameBits(boxMask(dims, {0, 0, 6}, {39, 19, 20})));
    // The full volume is unchanged by erosion, and closing never loses voxels at the border.
    Mask full(dims);
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x) full.set(x, y, z, true);
    EXPECT_TRUE(erodeMask(full, StructuringElement::ball(3)).sameBits(full));
    const Mask m = randomMask(dims, 0.5, 11);
    for (ElementShape shape : kShapes) {
        const StructuringElement e{shape, 1.0, RadiusUnit::Voxels};
        const Mask closed = closeMask(m, e), opened = openMask(m, e);
        EXPECT_EQ(voxelsNotIn(m, closed), 0) << elementShapeName(shape);  // closing is extensive
        EXPECT_EQ(voxelsNotIn(opened, m), 0) << elementShapeName(shape);  // opening is not
    }
}

TEST(Morphology, LargeRadiiClipToTheVolume) {
    const Dims dims{10, 9, 8};
    const Mask one = singleVoxel(dims, {3, 4, 5});
    EXPECT_EQ(dilateMask(one, StructuringElement::ball(100)).count(), voxelCount(dims));
    Mask holed = boxMask(dims, {0, 0, 0}, dims);
    holed.set(9, 8, 7, false);
    EXPECT_EQ(erodeMask(holed, StructuringElement::full26(50)).count(), 0);
    EXPECT_EQ(erodeMask(holed, StructuringElement::face6(3)).count(),
              naiveMorph(holed, StructuringElement::face6(3), false).count());
}

TEST(Morphology, WordBoundariesAtX63To65) {
    for (int64_t nx : {1, 2, 63, 64, 65, 127, 128, 130, 200}) {
        const Dims dims{nx, 5, 4};
        for (int64_t x : {int64_t(0), int64_t(62), int64_t(63), int64_t(64), int64_t(65),
                          int64_t(127), int64_t(128), nx - 1}) {
            if (x < 0 || x >= nx) continue;
            const Mask one = singleVoxel(dims, {x, 2, 1});
            for (ElementShape shape : kShapes)
                for (double r : {1.0, 2.0, 3.0}) {
                    const StructuringElement e{shape, r, RadiusUnit::Voxels};
                    const Mask d = dilateMask(one, e);
                    EXPECT_TRUE(d.sameBits(naiveMorph(one, e, true))) << nx << " " << x;
                    EXPECT_TRUE(paddingIsZero(d));
                }
        }
        // A row that is full up to x = nx - 1 erodes only from its interior end.
        Mask row = boxMask(dims, {nx / 2, 0, 0}, dims);
        for (ElementShape shape : kShapes) {
            const StructuringElement e{shape, 2.0, RadiusUnit::Voxels};
            const Mask er = erodeMask(row, e);
            EXPECT_TRUE(er.sameBits(naiveMorph(row, e, false))) << nx;
            EXPECT_TRUE(paddingIsZero(er));
        }
    }
}

TEST(Morphology, WideIntervalsUseDoublingCorrectly) {
    // Half widths from 3 to 200, across several words.
    const Dims dims{333, 3, 3};
    Mask m(dims);
    for (int64_t x : {0, 5, 63, 64, 150, 200, 332}) m.set(x, 1, 1, true);
    for (double r : {3.0, 7.0, 31.0, 63.0, 64.0, 65.0, 100.0, 200.0}) {
        const StructuringElement e = StructuringElement::full26(r);
        EXPECT_TRUE(dilateMask(m, e).sameBits(naiveMorph(m, e, true))) << r;
        const Mask inv = [&] {
            Mask full = boxMask(dims, {0, 0, 0}, dims);
            for (int64_t x : {5, 150, 290}) full.set(x, 1, 1, false);
            return full;
        }();
        EXPECT_TRUE(erodeMask(inv, e).sameBits(naiveMorph(inv, e, false))) << r;
    }
}

TEST(Morphology, MatchesNaiveReferenceOnRandomMasks) {
    const Dims sizes[] = {{37, 23, 19}, {65, 9, 13}, {129, 7, 5}, {3, 41, 17}};
    uint64_t seed = 1;
    for (const Dims& dims : sizes)
        for (double density : {0.15, 0.5, 0.85}) {
            const Mask m = randomMask(dims, density, seed++);
            for (ElementShape shape : kShapes)
                for (double r : {1.0, 2.0}) {
                    const StructuringElement e{shape, r, RadiusUnit::Voxels};
                    EXPECT_TRUE(dilateMask(m, e).sameBits(naiveMorph(m, e, true)))
                        << describe(e) << " " << formatDims(dims) << " " << density;
                    EXPECT_TRUE(erodeMask(m, e).sameBits(naiveMorph(m, e, false)))
                        << describe(e) << " " << formatDims(dims) << " " << density;
                }
        }
    // Blobs with larger and anisotropic millimetre elements.
    Geometry g;
    g.spacing = {0.33, 0.33, 1.0};
    Mask blobs = blobMask({71, 45, 21}, 12, 8, 99);
    blobs.geometry() = g;
    for (ElementShape shape : kShapes)
        for (double r : {0.7, 1.5}) {
            const StructuringElement e{shape, r, RadiusUnit::Millimetres};
            EXPECT_TRUE(dilateMask(blobs, e).sameBits(naiveMorph(blobs, e, true))) << describe(e);
            EXPECT_TRUE(erodeMask(blobs, e).sameBits(naiveMorph(blobs, e, false))) << describe(e);
        }
    // Integer radii from 4 on run as repeated unit passes: the same sets, also at the border.
    const Mask small = blobMask({23, 19, 17}, 6, 6, 17);
    for (ElementShape shape : {ElementShape::Face6, ElementShape::FaceEdge18, ElementShape::Full26})
        for (double r : {4.0, 5.0}) {
            const StructuringElement e{shape, r, RadiusUnit::Voxels};
            EXPECT_TRUE(dilateMask(small, e).sameBits(naiveMorph(small, e, true))) << describe(e);
            EXPECT_TRUE(erodeMask(small, e).sameBits(naiveMorph(small, e, false))) << describe(e);
        }
    const StructuringElement b3 = StructuringElement::ball(3.5);
    EXPECT_TRUE(dilateMask(blobs, b3).sameBits(naiveMorph(blobs, b3, true)));
    EXPECT_TRUE(erodeMask(blobs, b3).sameBits(naiveMorph(blobs, b3, false)));
}

TEST(Morphology, IndependentOfThreads) {
    const Mask m = blobMask({150, 97, 83}, 30, 12, 5);
    for (MorphologyOp op :
         {MorphologyOp::Erode, MorphologyOp::Dilate, MorphologyOp::Open, MorphologyOp::Close}) {
        const StructuringElement e = StructuringElement::ball(2);
        const Mask serial = applyMorphology(m, op, e, false);
        Mask one, two;
        {
            ThreadLimit limit(1);
            one = applyMorphology(m, op, e);
        }
        {
            ThreadLimit limit(2);
            two = applyMorphology(m, op, e);
        }
        EXPECT_TRUE(serial.sameBits(one));
        EXPECT_TRUE(serial.sameBits(two));
        EXPECT_EQ(hashMask(serial), hashMask(two));
    }
}

TEST(Morphology, ResultKeepsGeometry) {
    Geometry g;
    g.spacing = {0.5, 0.7, 2.0};
    g.origin = {1e6, -3, 4};
    Mask m({10, 10, 10}, g);
    m.set(5, 5, 5, true);
    EXPECT_EQ(dilateMask(m, StructuringElement::ball(1)).geometry(), g);
    EXPECT_EQ(erodeMask(m, StructuringElement::ball(1)).geometry(), g);
}
