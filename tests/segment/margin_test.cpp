// Margins and shells against exact expectations (a point grows to the ellipsoid of voxel centres
// within the distance; brute-force nearest-source distances at a large distance), against
// dilateMask / erodeMask with the equivalent millimetre ball on random and blob masks of awkward
// sizes and spacings, and against the analytic volume of spherical shells. Tiling and threads must
// not change a bit.
#include <gtest/gtest.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/halo_tiles.h"
#include "segment/margin.h"
#include "segment/mask_test_support.h"
#include "segment/morphology.h"
#include "segment/structuring_element.h"

using namespace cryoatlas;
using namespace cryoatlas::segment;

namespace {

Mask withSpacing(Mask m, const glm::dvec3& spacing) {
    m.geometry().spacing = spacing;
    return m;
}

// A union of random balls (voxel units): structure that survives shrinking, unlike white noise.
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

// Voxels set in a but not in b.
int64_t voxelsNotIn(const Mask& a, const Mask& b) {
    int64_t n = 0;
    for (int64_t i = 0; i < a.wordCount(); ++i) n += std::popcount(a.words()[i] & ~b.words()[i]);
    return n;
}

bool paddingIsZero(const Mask& m) {
    const uint64_t pad = ~m.lastWordMask();
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            if (m.row(y, z)[m.wordsPerRow() - 1] & pad) return false;
    return true;
}

// The definition by brute force: a voxel is within d of the nearest "source" (set voxels when
// growing, unset voxels when shrinking), with the ball's own arithmetic and tolerance.
Mask bruteForceMargin(const Mask& m, double d) {
    const glm::dvec3 s = m.geometry().spacing;
    const bool shrink = d < 0;
    const double r = std::abs(d) * (1 + 1e-9);
    std::vector<Dims> sources;
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x)
                if (m.get(x, y, z) != shrink) sources.push_back({x, y, z});
    Mask out(m.dims(), m.geometry());
    for (int64_t z = 0; z < m.dim(2); ++z)
        for (int64_t y = 0; y < m.dim(1); ++y)
            for (int64_t x = 0; x < m.dim(0); ++x) {
                bool near = false;
                for (const Dims& p : sources) {
                    const double dx = std::abs(double(x - p[0])) * s.x,
                                 dy = std::abs(double(y - p[1])) * s.y,
                                 dz = std::abs(double(z - p[2])) * s.z;
                    if (dx * dx + dy * dy + dz * dz <= r * r) {
                        near = true;
                        break;
                    }
                }
                if (near != shrink) out.set(x, y, z, true);
            }
    return out;
}

// Along some axes the halo reaches past 8 voxels at the larger distances (0.33 mm across, 0.25 mm
// deep), so both the window and the envelope passes are checked along y and z.
// The distance transform itself (not the morphology that marginMask uses for small balls), with
// its default passes, with envelopes only, with windows only, and mixed (windows up to a halo of
// 2 voxels, so one axis may take a window and another an envelope).
const detail::MarginTuning kTransforms[] = {
    {{0, 0, 0}, -1, false},
    {{0, 0, 0}, 0, false},
    {{0, 0, 0}, 1 << 20, false},
    {{0, 0, 0}, 2, false},
};

const glm::dvec3 kSpacings[] = {
    {1, 1, 1}, {0.5, 0.5, 0.5}, {0.33, 0.33, 1.0}, {0.7, 1.3, 2.9}, {1.0, 0.9, 0.25}};

}  // namespace

TEST(Margin, APointGrowsToTheEllipsoidOfVoxelCentresWithinTheDistance) {
    // 0.5 x 0.5 x 2 mm, 3 mm: 6 voxels along x and y, 1 along z; squared distances are
    // multiples of 0.25 mm^2, so "within 3 mm" has no rounding ambiguity at all.
    const Dims dims{31, 29, 9};
    const Dims c{15, 14, 4};
    Mask point = withSpacing(Mask(dims), {0.5, 0.5, 2.0});
    point.set(c[0], c[1], c[2], true);
    const Mask grown = marginMask(point, 3.0);
    int64_t expected = 0;
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x) {
                const double dx = double(x - c[0]) * 0.5, dy = double(y - c[1]) * 0.5,
                             dz = double(z - c[2]) * 2.0;
                const bool inside = dx * dx + dy * dy + dz * dz <= 9.0;
                expected += inside;
                ASSERT_EQ(grown.get(x, y, z), inside) << x << " " << y << " " << z;
            }
    EXPECT_EQ(grown.count(), expected);
    EXPECT_TRUE(grown.get(c[0] + 6, c[1], c[2]));  // exactly 3 mm away along x
    EXPECT_FALSE(grown.get(c[0] + 7, c[1], c[2]));
    EXPECT_TRUE(grown.get(c[0], c[1], c[2] + 1));  // 2 mm along z
    EXPECT_FALSE(grown.get(c[0], c[1], c[2] + 2));
    EXPECT_EQ(grown.geometry(), point.geometry());
    // Shrinking the ellipsoid by the same distance leaves the point's centre only where nothing
    // unset lies within 3 mm: the ellipsoid holds no other such voxel.
    const Mask shrunk = marginMask(grown, -3.0);
    EXPECT_TRUE(shrunk.sameBits(point));
}

TEST(Margin, EqualsMorphologyWithTheMillimetreBall) {
    // Awkward sizes (not multiples of 64, one word or several per row), masks dense and sparse,
    // distances on voxel-centre distances (1.0 mm at 0.5 mm, 0.99 = 3 * 0.33, sqrt(0.5) =
    // the diagonal of 0.5 mm voxels) and between them.
    const Dims sizes[] = {{70, 33, 21}, {13, 40, 17}, {130, 9, 11}};
    const double distances[] = {0.5, 0.99, 1.0, std::sqrt(0.5), 1.5, 2.0, 2.6, 3.3};
    int checked = 0;
    for (const Dims& dims : sizes)
        for (const glm::dvec3& s : kSpacings) {
            const Mask masks[] = {
                withSpacing(randomMask(dims, 0.15, 11), s),
                withSpacing(randomMask(dims, 0.85, 12), s),
                withSpacing(blobMask(dims, 12, 7, 13), s),
            };
            for (const Mask& m : masks)
                for (double d : distances) {
                    const StructuringElement ball =
                        StructuringElement::ball(d, RadiusUnit::Millimetres);
                    const Mask dilated = dilateMask(m, ball), eroded = erodeMask(m, ball);
                    EXPECT_TRUE(marginMask(m, d).sameBits(dilated));
                    EXPECT_TRUE(marginMask(m, -d).sameBits(eroded));
                    for (const detail::MarginTuning& tuning : kTransforms) {
                        const Mask grown = detail::marginMaskTuned(m, d, tuning);
                        const Mask shrunk = detail::marginMaskTuned(m, -d, tuning);
                        ASSERT_TRUE(grown.sameBits(dilated))
                            << formatDims(dims) << " s=" << s.x << "," << s.y << "," << s.z
                            << " d=" << d << " window " << tuning.windowMaxHalo;
                        ASSERT_TRUE(shrunk.sameBits(eroded))
                            << formatDims(dims) << " s=" << s.x << "," << s.y << "," << s.z
                            << " d=-" << d << " window " << tuning.windowMaxHalo;
                        ASSERT_TRUE(paddingIsZero(grown) && paddingIsZero(shrunk));
                        checked += 2;
                    }
                }
        }
    EXPECT_EQ(checked, 3 * 5 * 3 * 8 * 2 * 4);
}

TEST(Margin, WordBoundariesAndTinyVolumes) {
    for (const Dims& dims : {Dims{63, 5, 4}, Dims{64, 3, 3}, Dims{65, 4, 5}, Dims{129, 2, 3},
                             Dims{1, 1, 1}, Dims{1, 7, 1}, Dims{200, 1, 1}})
        for (double d : {0.7, 1.0, 2.3, 5.0}) {
            const Mask m = withSpacing(randomMask(dims, 0.3, uint64_t(dims[0] * 7 + dims[1])),
                                       {0.6, 1.0, 0.8});
            const StructuringElement ball = StructuringElement::ball(d, RadiusUnit::Millimetres);
            for (const detail::MarginTuning& tuning : kTransforms) {
                EXPECT_TRUE(detail::marginMaskTuned(m, d, tuning).sameBits(dilateMask(m, ball)))
                    << formatDims(dims);
                EXPECT_TRUE(detail::marginMaskTuned(m, -d, tuning).sameBits(erodeMask(m, ball)))
                    << formatDims(dims);
            }
        }
}

TEST(Margin, ZeroEmptyAndFullMasks) {
    const Mask m = withSpacing(blobMask({40, 30, 20}, 6, 6, 3), {0.4, 0.4, 1.2});
    EXPECT_TRUE(marginMask(m, 0.0).sameBits(m));
    EXPECT_TRUE(detail::marginMaskTuned(m, 0.0, kTransforms[0]).sameBits(m));
    EXPECT_EQ(marginMask(m, 0.0).geometry(), m.geometry());
    const Mask empty({40, 30, 20});
    EXPECT_EQ(marginMask(empty, 5.0).count(), 0);
    EXPECT_EQ(marginMask(empty, -5.0).count(), 0);
    EXPECT_TRUE(marginMask(Mask({0, 4, 4}), 2.0).empty());
    // A full volume does not shrink: voxels outside the volume take no part (erodeMask's border
    // convention), and it cannot grow.
    Mask full({40, 30, 20});
    setBox(full, VoxelBox{{0, 0, 0}, {40, 30, 20}});
    for (const detail::MarginTuning& tuning : kTransforms) {
        EXPECT_EQ(detail::marginMaskTuned(full, -7.0, tuning).count(), full.count());
        EXPECT_EQ(detail::marginMaskTuned(full, 7.0, tuning).count(), full.count());
        EXPECT_EQ(detail::marginMaskTuned(empty, 7.0, tuning).count(), 0);
    }
}

TEST(Margin, AnObjectCutByTheBorderKeepsItsCutFace) {
    // A box flush with x = 0 and z = max: shrinking moves only the faces inside the volume.
    Mask box({50, 40, 30});
    setBox(box, VoxelBox{{0, 10, 12}, {30, 30, 30}});
    Mask expected({50, 40, 30});
    setBox(expected, VoxelBox{{0, 13, 15}, {27, 27, 30}});
    EXPECT_TRUE(marginMask(box, -3.0).sameBits(expected));
    for (const detail::MarginTuning& tuning : kTransforms)
        EXPECT_TRUE(detail::marginMaskTuned(box, -3.0, tuning).sameBits(expected));
}

TEST(Margin, LargeDistancesAreExactAndFast) {
    // 40 mm at 1 mm: a halo larger than most of the volume. Growing a few points, and shrinking a
    // volume with a few holes, against the brute-force definition.
    const Dims dims{90, 70, 60};
    Mask points(dims);
    for (const Dims& p : {Dims{3, 5, 7}, Dims{80, 60, 50}, Dims{45, 10, 58}, Dims{20, 66, 30}})
        points.set(p[0], p[1], p[2], true);
    Mask holes(dims);
    setBox(holes, VoxelBox{{0, 0, 0}, dims});
    for (const Dims& p : {Dims{0, 0, 0}, Dims{89, 35, 20}, Dims{40, 40, 40}})
        holes.set(p[0], p[1], p[2], false);
    for (double d : {40.0, 40.5, 23.2}) {
        const Mask grownRef = bruteForceMargin(points, d), shrunkRef = bruteForceMargin(holes, -d);
        EXPECT_TRUE(marginMask(points, d).sameBits(grownRef)) << d;
        EXPECT_TRUE(marginMask(holes, -d).sameBits(shrunkRef)) << d;
        for (const detail::MarginTuning& tuning : kTransforms) {
            const auto t0 = std::chrono::steady_clock::now();
            const Mask grown = detail::marginMaskTuned(points, d, tuning);
            const Mask shrunk = detail::marginMaskTuned(holes, -d, tuning);
            const double seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            EXPECT_TRUE(grown.sameBits(grownRef)) << d << " window " << tuning.windowMaxHalo;
            EXPECT_TRUE(shrunk.sameBits(shrunkRef)) << d << " window " << tuning.windowMaxHalo;
            // Not a benchmark: a guard against a cost that grows with the cube of the distance
            // (each of these takes well under a second).
            EXPECT_LT(seconds, 20.0) << d;
        }
    }
    // And on a blob mask, against the morphology (a ball of 40 voxels, still accepted there).
    const Mask blobs = blobMask({100, 80, 70}, 10, 12, 21);
    const Mask dilated = dilateMask(blobs, StructuringElement::ball(40, RadiusUnit::Millimetres));
    const Mask eroded = erodeMask(blobs, StructuringElement::ball(4.5, RadiusUnit::Millimetres));
    EXPECT_TRUE(marginMask(blobs, 40).sameBits(dilated));
    EXPECT_TRUE(detail::marginMaskTuned(blobs, 40, kTransforms[0]).sameBits(dilated));
    EXPECT_TRUE(detail::marginMaskTuned(blobs, -4.5, kTransforms[1]).sameBits(eroded));
    // 60 mm: past the morphology's break-even, so marginMask runs the transform itself.
    const Mask far = dilateMask(blobs, StructuringElement::ball(60, RadiusUnit::Millimetres));
    EXPECT_TRUE(marginMask(blobs, 60).sameBits(far));
    // Distances far beyond the volume reach everything, without overflow.
    Mask one({30, 20, 10});
    one.set(0, 0, 0, true);
    EXPECT_EQ(marginMask(one, 300.0).count(), 30 * 20 * 10);
    EXPECT_EQ(marginMask(one, 1e300).count(), 30 * 20 * 10);
}

TEST(Margin, ResultDoesNotDependOnThreadsOrTiles) {
    const Mask m = withSpacing(blobMask({150, 70, 45}, 25, 9, 5), {0.45, 0.6, 1.1});
    const Dims tiles[] = {{64, 5, 3}, {64, 17, 5}, {128, 64, 8}, {192, 70, 45}, {64, 1000, 1000}};
    for (double d : {1.2, -4.0, 13.0, -13.0}) {
        const std::string expected = hashMask(marginMask(m, d, false));
        {
            ThreadLimit limit(2);
            EXPECT_EQ(hashMask(marginMask(m, d, true)), expected) << d;
        }
        EXPECT_EQ(hashMask(marginMask(m, d, true)), expected) << d;
        for (detail::MarginTuning tuning : kTransforms) {
            EXPECT_EQ(hashMask(detail::marginMaskTuned(m, d, tuning, false)), expected) << d;
            for (const Dims& t : tiles) {
                tuning.tileSize = t;
                EXPECT_EQ(hashMask(detail::marginMaskTuned(m, d, tuning, true)), expected)
                    << d << " " << formatDims(t) << " window " << tuning.windowMaxHalo;
            }
        }
    }
    EXPECT_THROW(detail::marginMaskTuned(m, 1.0, {{50, 8, 8}, -1, false}), UsageError);
}

TEST(Margin, ShellVolumesOfABallMatchTheAnalyticShells) {
    // A ball of radius R voxels (1 mm); a shell of thickness t has volume 4/3 pi (R1^3 - R0^3)
    // between its radii. Digitisation moves each bounding sphere by under a voxel, so the count
    // may differ by at most one voxel layer: the area of the outer sphere times the voxel size.
    // (Distances are between voxel centres, so a centred shell needs t / 2 >= 1 voxel: with
    // t = 1 both margins of 0.5 voxels are the identity and the shell is empty.)
    const double R = 20;
    const Dims dims{61, 60, 59};
    const glm::dvec3 centre(30.2, 29.6, 29.3);
    Mask ball(dims);
    paintSphere(ball, centre, R);
    const double pi = std::numbers::pi;
    auto sphere = [&](double r) { return 4.0 / 3.0 * pi * r * r * r; };
    for (double t : {2.0, 2.5, 4.0}) {
        const Mask inside = hollowMask(ball, t, ShellSide::Inside);
        const Mask outside = hollowMask(ball, t, ShellSide::Outside);
        const Mask centred = hollowMask(ball, t, ShellSide::Centred);
        EXPECT_NEAR(double(inside.count()), sphere(R) - sphere(R - t), 4 * pi * R * R) << t;
        EXPECT_NEAR(double(outside.count()), sphere(R + t) - sphere(R), 4 * pi * (R + t) * (R + t))
            << t;
        EXPECT_NEAR(double(centred.count()), sphere(R + t / 2) - sphere(R - t / 2),
                    4 * pi * (R + t / 2) * (R + t / 2))
            << t;
        EXPECT_EQ(voxelsNotIn(inside, ball), 0);                 // inside the mask
        EXPECT_EQ(outside.count(), voxelsNotIn(outside, ball));  // disjoint from it
        EXPECT_TRUE(inside.sameBits(hollowMask(ball, t, ShellSide::Inside, false)));
    }
    EXPECT_EQ(hollowMask(ball, 1.0, ShellSide::Centred).count(), 0);
    EXPECT_GT(hollowMask(ball, 1.0, ShellSide::Inside).count(), 0);
    // Anisotropic: a ball of radius 10 mm on 0.5 x 0.5 x 1 mm voxels, a 2 mm outside shell.
    Mask aniso = withSpacing(Mask({60, 60, 30}), {0.5, 0.5, 1.0});
    for (int64_t z = 0; z < 30; ++z)
        for (int64_t y = 0; y < 60; ++y)
            for (int64_t x = 0; x < 60; ++x) {
                const double dx = (double(x) - 29.7) * 0.5, dy = (double(y) - 30.1) * 0.5,
                             dz = double(z) - 14.6;
                if (dx * dx + dy * dy + dz * dz <= 100) aniso.set(x, y, z, true);
            }
    const double voxel = 0.5 * 0.5 * 1.0;
    const Mask shell = hollowMask(aniso, 2.0, ShellSide::Outside);
    EXPECT_NEAR(double(shell.count()) * voxel, sphere(12) - sphere(10), 4 * pi * 12 * 12 * 1.0);
}

TEST(Margin, NamesAndBadInput) {
    for (ShellSide s : {ShellSide::Inside, ShellSide::Outside, ShellSide::Centred})
        EXPECT_EQ(shellSideFromName(shellSideName(s)), s);
    EXPECT_EQ(shellSideName(ShellSide::Centred), "centred");
    EXPECT_THROW(shellSideFromName("middle"), InputError);
    try {
        shellSideFromName("middle");
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("inside, outside, centred"), std::string::npos);
    }
    const Mask m = blobMask({20, 20, 20}, 3, 5, 1);
    EXPECT_THROW(marginMask(m, std::nan("")), InputError);
    EXPECT_THROW(marginMask(m, INFINITY), InputError);
    EXPECT_THROW(marginMask(m, -INFINITY), InputError);
    EXPECT_THROW(marginMask(withSpacing(m, {1, 0, 1}), 1.0), InputError);
    EXPECT_THROW(marginMask(withSpacing(m, {1, 1, std::nan("")}), 1.0), InputError);
    EXPECT_THROW(marginMask(withSpacing(m, {-1, 1, 1}), 0.0), InputError);
    EXPECT_THROW(hollowMask(m, 0.0, ShellSide::Inside), InputError);
    EXPECT_THROW(hollowMask(m, -1.0, ShellSide::Outside), InputError);
    EXPECT_THROW(hollowMask(m, std::nan(""), ShellSide::Centred), InputError);
    try {
        marginMask(m, std::nan(""));
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("margin distance"), std::string::npos);
    }
}
