// Colour classification: the bit table and every direct kernel give identical masks, equal to
// the per-voxel definition, on random volumes (0 and 255 included) and several sets; exact
// voxel counts for spheres; regions, threads, empty sets and borders.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <glm/gtc/matrix_transform.hpp>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/mask_test_support.h"
#include "segment/colour_classifier.h"

namespace cryoatlas::segment {
namespace {

Ellipsoid sphere(glm::dvec3 c, double radius) {
    return Ellipsoid(c, glm::dmat3(1.0), {1, 1, 1}, radius);
}

// Sets that exercise the corners of the definition.
std::vector<EllipsoidSet> testSets() {
    std::vector<EllipsoidSet> sets;
    sets.push_back(
        {{Ellipsoid({150.3, 80.6, 60.2}, rotation(0.3, -0.5, 1.1), {300, 60, 20}, 2.7)}});
    sets.push_back({{Ellipsoid({150.3, 80.6, 60.2}, rotation(0.3, -0.5, 1.1), {300, 60, 20}, 2.7),
                     Ellipsoid({40, 200, 220}, rotation(1.0, 0.2, 0.1), {900, 40, 10}, 3.0)}});
    // Dyadic spheres: many lattice points lie exactly on the boundary, where the SIMD kernels'
    // float filter cannot decide and the exact form must.
    sets.push_back({{sphere({100, 150, 128}, 10), sphere({30.5, 40.25, 200}, 7.5)}});
    // Four, reaching past the cube, thin, and ill-conditioned (1e8).
    sets.push_back(
        {{Ellipsoid({0, 0, 0}, rotation(0.2, 0.1, 0.7), {2000, 500, 300}, 2.0),
          Ellipsoid({255, 255, 255}, rotation(0.5, 0.5, 0.5), {1500, 900, 100}, 2.5),
          Ellipsoid({128, 30, 250}, rotation(-0.4, 0.8, 0.0), {4000, 1.0 / 12, 1.0 / 12}, 3.0),
          Ellipsoid({100, 100, 100}, rotation(0.1, 0.2, 0.3), {1e4, 1, 1e4 * kRelativeEigenFloor},
                    3.0)}});
    // Eight, including one far outside the cube (no member) and one centred outside it.
    EllipsoidSet eight;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> pos(20, 235), ang(-3, 3), var(5, 400);
    for (int i = 0; i < 6; ++i)
        eight.ellipsoids.push_back(Ellipsoid({pos(rng), pos(rng), pos(rng)},
                                             rotation(ang(rng), ang(rng), ang(rng)),
                                             {var(rng), var(rng), var(rng)}, 2.5));
    eight.ellipsoids.push_back(sphere({-500, 128, 128}, 10));
    eight.ellipsoids.push_back(
        Ellipsoid({-30, 128, 300}, rotation(0.3, 0.2, 0.1), {1e4, 3e3, 1e3}, 1.5));
    sets.push_back(eight);
    return sets;
}

// Random colours: uniform over the cube, values pinned to 0 and 255, and clusters near the
// ellipsoids' centres so that boundaries are crossed often.
Volume<Rgb8> randomVolume(const Dims& dims, const EllipsoidSet& near, uint32_t seed) {
    Volume<Rgb8> v(dims);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> any(0, 255), pick(0, 9);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int64_t i = 0; i < v.size(); ++i) {
        Rgb8& c = v.data()[i];
        const int k = pick(rng);
        if (k < 3 || near.empty()) {
            c = Rgb8{uint8_t(any(rng)), uint8_t(any(rng)), uint8_t(any(rng))};
        } else if (k < 4) {
            c = Rgb8{uint8_t(any(rng) & 1 ? 255 : 0), uint8_t(any(rng) & 1 ? 255 : 0),
                     uint8_t(any(rng))};
        } else {
            const Ellipsoid& e = near.ellipsoids[size_t(any(rng)) % near.size()];
            const glm::dvec3 semi = e.semiAxes();
            glm::dvec3 p = e.centre();
            for (int a = 0; a < 3; ++a) p += e.axes()[a] * (semi[a] * 0.7 * n(rng));
            auto byte = [](double x) { return uint8_t(std::clamp(std::lround(x), 0l, 255l)); };
            c = Rgb8{byte(p.x), byte(p.y), byte(p.z)};
        }
    }
    return v;
}

Mask reference(const Volume<Rgb8>& v, const EllipsoidSet& set, const VoxelBox& box) {
    Mask m(v.dims(), v.geometry());
    for (int64_t z = box.begin[2]; z < box.end[2]; ++z)
        for (int64_t y = box.begin[1]; y < box.end[1]; ++y)
            for (int64_t x = box.begin[0]; x < box.end[0]; ++x)
                if (set.contains(v(x, y, z))) m.set(x, y, z, true);
    return m;
}

bool paddingClear(const Mask& m) {
    for (int64_t r = 0; r < m.rowCount(); ++r)
        if (m.words()[r * m.wordsPerRow() + m.wordsPerRow() - 1] & ~m.lastWordMask()) return false;
    return true;
}

TEST(ColourTable, EqualsTheDefinitionOnTheWholeCube) {
    for (const EllipsoidSet& set : testSets()) {
        const ColourTable table(set);
        int64_t members = 0, mismatches = 0;
        for (int b = 0; b < 256; ++b)
            for (int g = 0; g < 256; ++g)
                for (int r = 0; r < 256; ++r) {
                    const Rgb8 c{uint8_t(r), uint8_t(g), uint8_t(b)};
                    const bool want = set.contains(c);
                    members += want;
                    mismatches += want != table.contains(c);
                }
        EXPECT_EQ(mismatches, 0);
        EXPECT_EQ(table.count(), members);
        EXPECT_GT(members, 0);
    }
}

TEST(ColourTable, ThreadedEqualsSerial) {
    const EllipsoidSet set = testSets()[3];
    const ColourTable a(set, true), b(set, false);
    EXPECT_TRUE(std::equal(a.words(), a.words() + ColourTable::kWordCount, b.words()));
}

TEST(Classify, TableAndEveryDirectKernelAreIdentical) {
    const auto kernels = detail::supportedDirectKernels();
    uint32_t seed = 1;
    for (const EllipsoidSet& set : testSets())
        for (const Dims& dims :
             {Dims{131, 37, 5}, Dims{64, 8, 3}, Dims{1, 50, 2}, Dims{200, 1, 1}}) {
            const Volume<Rgb8> v = randomVolume(dims, set, seed++);
            const Mask want = reference(v, set, VoxelBox{{0, 0, 0}, dims});
            const Mask table = classify(v, set, ClassifyMethod::Table);
            EXPECT_TRUE(table.sameBits(want)) << "table, dims " << formatDims(dims);
            for (auto k : kernels) {
                const Mask direct = detail::classifyDirect(v, set, k);
                EXPECT_TRUE(direct.sameBits(want)) << detail::directKernelName(k) << ", dims "
                                                   << formatDims(dims) << ", set of " << set.size();
                EXPECT_TRUE(paddingClear(direct));
            }
            EXPECT_TRUE(classify(v, set, ClassifyMethod::Direct).sameBits(want));
            EXPECT_TRUE(classify(v, set, ClassifyMethod::Auto).sameBits(want));
            EXPECT_GT(want.count(), 0);
            EXPECT_LT(want.count(), v.size());
        }
}

TEST(Classify, EveryTripleOfTheCubeAsAVolume) {
    // One voxel per 8-bit triple: direct must equal the table on all 2^24 colours.
    Volume<Rgb8> v({256, 256, 256});
    for (int b = 0; b < 256; ++b)
        for (int g = 0; g < 256; ++g)
            for (int r = 0; r < 256; ++r) v(r, g, b) = Rgb8{uint8_t(r), uint8_t(g), uint8_t(b)};
    for (const EllipsoidSet& set : testSets()) {
        const Mask table = classify(v, set, ClassifyMethod::Table);
        for (auto k : detail::supportedDirectKernels())
            EXPECT_TRUE(detail::classifyDirect(v, set, k).sameBits(table))
                << detail::directKernelName(k) << ", set of " << set.size();
    }
}

TEST(Classify, SmallEllipsoidsFarFromBlackAreExactOnTheWholeCube) {
    // The SIMD filters evaluate the form in x rather than x - origin, so their error bound grows
    // with |x|: small and thin ellipsoids near (255, 255, 255), whose form spans a tiny range
    // against large x terms, leave the most voxels to the exact form. Direct must still equal
    // the table on all 2^24 colours.
    Volume<Rgb8> v({256, 256, 256});
    for (int b = 0; b < 256; ++b)
        for (int g = 0; g < 256; ++g)
            for (int r = 0; r < 256; ++r) v(r, g, b) = Rgb8{uint8_t(r), uint8_t(g), uint8_t(b)};
    const std::vector<EllipsoidSet> sets = {
        {{sphere({250.5, 250.25, 249.75}, 1.3)}},
        {{sphere({254, 254, 254}, 2), sphere({253.5, 128.5, 255}, 4)}},
        {{Ellipsoid({240.3, 230.7, 250.1}, rotation(0.7, -0.3, 0.4), {40, 1.0 / 12, 1.0 / 12}, 2.0),
          Ellipsoid({200.2, 250.9, 245.6}, rotation(-1.2, 0.5, 2.0), {300, 2, 0.5}, 1.5)}},
    };
    for (const EllipsoidSet& set : sets) {
        const Mask table = classify(v, set, ClassifyMethod::Table);
        EXPECT_GT(table.count(), 0);
        for (auto k : detail::supportedDirectKernels())
            EXPECT_TRUE(detail::classifyDirect(v, set, k).sameBits(table))
                << detail::directKernelName(k) << ", set of " << set.size();
    }
}

TEST(Classify, EveryWordIsWrittenOnRecycledMemory) {
    // Masks are allocated without a zero fill: a mask freed with every bit set, whose memory the
    // next allocation of the same size most likely reuses, must not leak into a region's result.
    const EllipsoidSet set = testSets()[1];
    const Volume<Rgb8> v = randomVolume({150, 20, 6}, set, 7);
    for (const VoxelBox& box : {VoxelBox{{3, 2, 1}, {130, 17, 5}}, VoxelBox{{64, 0, 0}, {128, 20, 6}},
                                VoxelBox{{0, 0, 0}, {150, 20, 6}}}) {
        for (auto method : {ClassifyMethod::Direct, ClassifyMethod::Table}) {
            {
                Mask dirty(v.dims());
                std::fill(dirty.words(), dirty.words() + dirty.wordCount(), ~uint64_t(0));
            }
            const Mask m = classify(v, set, method, box);
            EXPECT_TRUE(m.sameBits(reference(v, set, box))) << classifyMethodName(method);
            EXPECT_TRUE(paddingClear(m));
        }
    }
}

TEST(Classify, SphereGivesExactlyTheExpectedVoxels) {
    Volume<Rgb8> v({256, 256, 1});
    for (int g = 0; g < 256; ++g)
        for (int r = 0; r < 256; ++r) v(r, g, 0) = Rgb8{uint8_t(r), uint8_t(g), 128};
    // Integer centre, integer radius: boundary points are members.
    EllipsoidSet set{{sphere({100, 150, 128}, 10)}};
    int64_t want = 0;
    for (int g = 0; g < 256; ++g)
        for (int r = 0; r < 256; ++r) want += (r - 100) * (r - 100) + (g - 150) * (g - 150) <= 100;
    EXPECT_EQ(want, 317);  // lattice points in a disc of radius 10
    for (auto method : {ClassifyMethod::Direct, ClassifyMethod::Table}) {
        const Mask m = classify(v, set, method);
        EXPECT_EQ(m.count(), want);
        for (int g = 0; g < 256; ++g)
            for (int r = 0; r < 256; ++r)
                ASSERT_EQ(m.get(r, g, 0), (r - 100) * (r - 100) + (g - 150) * (g - 150) <= 100);
    }
    // A dyadic centre and radius: still exact.
    set = {{sphere({100.5, 50.25, 130}, 7.5)}};
    want = 0;
    for (int g = 0; g < 256; ++g)
        for (int r = 0; r < 256; ++r)
            want += (r - 100.5) * (r - 100.5) + (g - 50.25) * (g - 50.25) + 4 <= 56.25;
    EXPECT_GT(want, 100);
    for (auto method : {ClassifyMethod::Direct, ClassifyMethod::Table})
        EXPECT_EQ(classify(v, set, method).count(), want);
}

TEST(Classify, RegionRestriction) {
    const EllipsoidSet set = testSets()[1];
    const Volume<Rgb8> v = randomVolume({150, 20, 6}, set, 99);
    const Mask full = classify(v, set, ClassifyMethod::Direct);
    for (const VoxelBox& box :
         {VoxelBox{{3, 2, 1}, {130, 17, 5}}, VoxelBox{{64, 0, 0}, {128, 20, 6}},
          VoxelBox{{70, 5, 2}, {71, 6, 3}}, VoxelBox{{0, 0, 0}, {150, 20, 6}}}) {
        for (auto method : {ClassifyMethod::Direct, ClassifyMethod::Table}) {
            const Mask m = classify(v, set, method, box);
            EXPECT_TRUE(m.sameBits(reference(v, set, box)));
            for (int64_t z = 0; z < 6; ++z)
                for (int64_t y = 0; y < 20; ++y)
                    for (int64_t x = 0; x < 150; ++x) {
                        const bool in = x >= box.begin[0] && x < box.end[0] && y >= box.begin[1] &&
                                        y < box.end[1] && z >= box.begin[2] && z < box.end[2];
                        ASSERT_EQ(m.get(x, y, z), in && full.get(x, y, z));
                    }
        }
    }
    // An empty box is valid; a box outside the volume is an error naming the region.
    EXPECT_EQ(classify(v, set, ClassifyMethod::Direct, VoxelBox{{5, 5, 5}, {5, 9, 6}}).count(), 0);
    EXPECT_THROW(classify(v, set, ClassifyMethod::Direct, VoxelBox{{0, 0, 0}, {151, 20, 6}}),
                 InputError);
    EXPECT_THROW(classify(v, set, ClassifyMethod::Table, VoxelBox{{-1, 0, 0}, {10, 20, 6}}),
                 InputError);
    EXPECT_THROW(
        classify(v, EllipsoidSet{}, ClassifyMethod::Direct, VoxelBox{{9, 0, 0}, {8, 20, 6}}),
        InputError);
}

TEST(Classify, OneAndTwoThreadsAreIdentical) {
    for (const EllipsoidSet& set : testSets()) {
        const Volume<Rgb8> v = randomVolume({300, 70, 9}, set, 4);
        Mask one, two, serial;
        for (auto method : {ClassifyMethod::Direct, ClassifyMethod::Table}) {
            {
                ThreadLimit limit(1);
                one = classify(v, set, method);
            }
            {
                ThreadLimit limit(2);
                two = classify(v, set, method);
            }
            serial = classify(v, set, method, std::nullopt, false);
            EXPECT_TRUE(one.sameBits(two));
            EXPECT_TRUE(one.sameBits(serial));
            EXPECT_EQ(hashMask(one), hashMask(two));
        }
    }
}

TEST(Classify, EmptySetGivesAnEmptyMask) {
    const Volume<Rgb8> v = randomVolume({70, 3, 2}, {}, 8);
    for (auto method : {ClassifyMethod::Auto, ClassifyMethod::Direct, ClassifyMethod::Table}) {
        const Mask m = classify(v, EllipsoidSet{}, method);
        EXPECT_EQ(m.dims(), v.dims());
        EXPECT_EQ(m.count(), 0);
    }
    // A set whose only ellipsoid lies outside the cube is empty too.
    EXPECT_EQ(classify(v, EllipsoidSet{{sphere({-100, 0, 0}, 5)}}).count(), 0);
    EXPECT_EQ(ColourTable(EllipsoidSet{{sphere({-100, 0, 0}, 5)}}).count(), 0);
}

TEST(Classify, MasksTouchingTheBorderAndPadding) {
    // Every voxel inside: a full mask whose padding bits stay zero, for widths around 64.
    const EllipsoidSet set{{Ellipsoid({128, 128, 128}, glm::dmat3(1.0), {1e4, 1e4, 1e4}, 3.0)}};
    for (int64_t w : {1, 63, 64, 65, 127, 128, 129}) {
        const Volume<Rgb8> v = randomVolume({w, 3, 2}, {}, uint32_t(w));
        for (auto method : {ClassifyMethod::Direct, ClassifyMethod::Table}) {
            const Mask m = classify(v, set, method);
            EXPECT_EQ(m.count(), v.size()) << w;
            EXPECT_TRUE(paddingClear(m));
        }
        for (auto k : detail::supportedDirectKernels()) {
            const Mask m = detail::classifyDirect(v, set, k);
            EXPECT_EQ(m.count(), v.size()) << w << " " << detail::directKernelName(k);
        }
    }
    // An object on the volume's faces only.
    Volume<Rgb8> v({70, 5, 4}, Rgb8{0, 0, 255});
    for (int64_t z = 0; z < 4; ++z)
        for (int64_t y = 0; y < 5; ++y) {
            v(0, y, z) = Rgb8{200, 10, 10};
            v(69, y, z) = Rgb8{200, 10, 10};
        }
    const EllipsoidSet red{{sphere({200, 10, 10}, 3)}};
    for (auto method : {ClassifyMethod::Direct, ClassifyMethod::Table}) {
        const Mask m = classify(v, red, method);
        EXPECT_EQ(m.count(), 2 * 5 * 4);
        EXPECT_TRUE(m.get(0, 4, 3));
        EXPECT_TRUE(m.get(69, 0, 0));
        EXPECT_FALSE(m.get(1, 0, 0));
    }
}

TEST(Classify, KeepsTheVolumeGeometry) {
    Geometry g;
    g.spacing = {0.33, 0.33, 1.0};
    g.origin = {1e6, -5, 3};
    const Volume<Rgb8> v({10, 10, 2}, Rgb8{1, 2, 3}, g);
    EXPECT_EQ(classify(v, EllipsoidSet{{sphere({1, 2, 3}, 1)}}).geometry(), g);
}

TEST(EllipsoidSet, JsonRoundTripAndErrors) {
    const EllipsoidSet set = testSets()[3];
    const EllipsoidSet back = ellipsoidSetFromJson(nlohmann::json::parse(toJson(set).dump()));
    EXPECT_TRUE(back == set);
    EXPECT_TRUE(ellipsoidSetFromJson(toJson(EllipsoidSet{})).empty());
    EXPECT_THROW(ellipsoidSetFromJson(nlohmann::json::array()), InputError);
    EXPECT_THROW(ellipsoidSetFromJson(nlohmann::json{{"ellipsoids", 3}}), InputError);
    nlohmann::json bad = toJson(set);
    bad["ellipsoids"][1]["sigma2"][0] = -1.0;
    try {
        ellipsoidSetFromJson(bad);
        ADD_FAILURE();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("ellipsoids[1]"), std::string::npos) << e.what();
    }
}

TEST(Classify, MethodNamesAndAuto) {
    EXPECT_EQ(parseClassifyMethod("table"), ClassifyMethod::Table);
    EXPECT_EQ(parseClassifyMethod("direct"), ClassifyMethod::Direct);
    EXPECT_EQ(parseClassifyMethod("auto"), ClassifyMethod::Auto);
    EXPECT_THROW(parseClassifyMethod("lut"), InputError);
    // The cost model: direct for one ellipsoid with a SIMD kernel; the table for a large set on
    // a large volume; direct for one slice, where building the table would dominate.
    const auto sets = testSets();
    const bool simd = detail::bestDirectKernel() != detail::DirectKernel::Portable;
    if (simd) {
        EXPECT_EQ(chooseClassifyMethod(sets[0], 1 << 26), ClassifyMethod::Direct);
    }
    EllipsoidSet many;
    for (int i = 0; i < 64; ++i) many.ellipsoids.push_back(sphere({2.0 * i, 100, 100}, 5));
    EXPECT_EQ(chooseClassifyMethod(many, 1 << 26), ClassifyMethod::Table);
    EXPECT_EQ(chooseClassifyMethod(sets[4], 512 * 512), ClassifyMethod::Direct);
    EXPECT_EQ(chooseClassifyMethod(EllipsoidSet{}, 1 << 26), ClassifyMethod::Direct);
    // Whatever it picks, the mask is the same.
    const Volume<Rgb8> v = randomVolume({100, 10, 3}, many, 12);
    EXPECT_TRUE(classify(v, many, ClassifyMethod::Auto)
                    .sameBits(classify(v, many, ClassifyMethod::Direct)));
}

}  // namespace
}  // namespace cryoatlas::segment
