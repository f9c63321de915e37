// Threshold classification: exact inclusive bounds for 8-, 16-bit and float volumes, NaN voxels
// never inside, bad bounds rejected, regions, threads and padding.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/threshold_classifier.h"

namespace cryoatlas::segment {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

template <typename T, typename Pred>
Mask reference(const Volume<T>& v, Pred inside) {
    Mask m(v.dims());
    for (int64_t z = 0; z < v.dim(2); ++z)
        for (int64_t y = 0; y < v.dim(1); ++y)
            for (int64_t x = 0; x < v.dim(0); ++x) m.set(x, y, z, inside(v(x, y, z)));
    return m;
}

bool paddingClear(const Mask& m) {
    for (int64_t r = 0; r < m.rowCount(); ++r)
        if (m.words()[r * m.wordsPerRow() + m.wordsPerRow() - 1] & ~m.lastWordMask()) return false;
    return true;
}

TEST(Threshold, UInt8InclusiveBounds) {
    Volume<uint8_t> v({256, 3, 2});
    for (int64_t z = 0; z < 2; ++z)
        for (int64_t y = 0; y < 3; ++y)
            for (int64_t x = 0; x < 256; ++x) v(x, y, z) = uint8_t(x);
    auto count = [&](double lo, double hi) { return classifyThreshold(v, {lo, hi}).count(); };
    EXPECT_EQ(count(10, 20), 11 * 6);
    EXPECT_EQ(count(10.5, 20), 10 * 6);   // 11..20
    EXPECT_EQ(count(10, 19.99), 10 * 6);  // 10..19
    EXPECT_EQ(count(0, 255), 256 * 6);
    EXPECT_EQ(count(-1e9, 1e9), 256 * 6);
    EXPECT_EQ(count(-5, 3.2), 4 * 6);
    EXPECT_EQ(count(300, 400), 0);
    EXPECT_EQ(count(-10, -1), 0);
    EXPECT_EQ(count(7.2, 7.8), 0);  // no integer inside
    EXPECT_EQ(count(255, 255), 6);
    const Mask m = classifyThreshold(v, {100, 150});
    EXPECT_TRUE(m.get(100, 0, 0));
    EXPECT_TRUE(m.get(150, 2, 1));
    EXPECT_FALSE(m.get(99, 0, 0));
    EXPECT_FALSE(m.get(151, 0, 0));
}

TEST(Threshold, UInt16AndRandomVolumes) {
    std::mt19937 rng(2);
    std::uniform_int_distribution<int> any(0, 65535);
    Volume<uint16_t> v({131, 17, 3});
    for (int64_t i = 0; i < v.size(); ++i) v.data()[i] = uint16_t(any(rng));
    v.data()[0] = 0;
    v.data()[1] = 65535;
    for (auto [lo, hi] : {std::pair{1000.0, 40000.0}, {0.0, 65535.0}, {0.0, 0.0}, {65535.0, 7e4}}) {
        const Mask m = classifyThreshold(v, {lo, hi});
        EXPECT_TRUE(m.sameBits(reference(v, [&](uint16_t x) { return x >= lo && x <= hi; })));
        EXPECT_TRUE(paddingClear(m));
    }
    EXPECT_TRUE(classifyThreshold(v, {0, 0}).get(0, 0, 0));
    EXPECT_TRUE(classifyThreshold(v, {65535, 65535}).get(1, 0, 0));
}

TEST(Threshold, FloatWithNaNAndInf) {
    Volume<float> v({70, 2, 1}, 0.0f);
    const float nan = std::numeric_limits<float>::quiet_NaN(),
                inf = std::numeric_limits<float>::infinity();
    for (int64_t x = 0; x < 70; ++x) v(x, 0, 0) = float(x) - 35.5f;
    v(0, 1, 0) = nan;
    v(1, 1, 0) = inf;
    v(2, 1, 0) = -inf;
    v(3, 1, 0) = -0.0f;
    v(4, 1, 0) = std::nextafter(1000.0f, 0.0f);     // just below hi
    v(5, 1, 0) = std::nextafter(1000.0f, 2000.0f);  // just above hi
    v(6, 1, 0) = 1000.0f;
    const Mask m = classifyThreshold(v, {-0.5, 1000.0});
    EXPECT_FALSE(m.get(0, 1, 0));  // NaN is never inside
    EXPECT_FALSE(m.get(1, 1, 0));
    EXPECT_FALSE(m.get(2, 1, 0));
    EXPECT_TRUE(m.get(3, 1, 0));
    EXPECT_TRUE(m.get(4, 1, 0));
    EXPECT_FALSE(m.get(5, 1, 0));
    EXPECT_TRUE(m.get(6, 1, 0));
    EXPECT_TRUE(m.get(35, 0, 0));   // -0.5
    EXPECT_FALSE(m.get(34, 0, 0));  // -1.5
    // The widest finite interval still excludes NaN and the infinities.
    const Mask all = classifyThreshold(
        v, {-std::numeric_limits<double>::max(), std::numeric_limits<double>::max()});
    EXPECT_EQ(all.count(), 140 - 3);
    // The interval is compared in double: 0.1 (double) is not the float 0.1f.
    Volume<float> w({1, 1, 1}, 0.1f);
    EXPECT_EQ(classifyThreshold(w, {0.1, 1.0}).count(), double(0.1f) >= 0.1 ? 1 : 0);
}

TEST(Threshold, BadBoundsAreClearErrors) {
    const Volume<uint8_t> v({4, 4, 4});
    for (auto t :
         {ThresholdInterval{kNaN, 1}, ThresholdInterval{0, kNaN}, ThresholdInterval{-kInf, 1},
          ThresholdInterval{0, kInf}, ThresholdInterval{5, 4}})
        EXPECT_THROW(classifyThreshold(v, t), InputError);
    try {
        classifyThreshold(v, {5, 4});
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("lo must be <= hi"), std::string::npos) << e.what();
    }
    EXPECT_THROW(classifyThreshold(Volume<float>({2, 2, 2}), {kNaN, 0}), InputError);
}

TEST(Threshold, JsonRoundTripAndErrors) {
    const ThresholdInterval t{-1024.5, 3071.25};
    EXPECT_EQ(thresholdFromJson(nlohmann::json::parse(toJson(t).dump())), t);
    EXPECT_THROW(thresholdFromJson(nlohmann::json{{"lo", 1}}), InputError);
    EXPECT_THROW(thresholdFromJson(nlohmann::json{{"lo", 1}, {"hi", "2"}}), InputError);
    EXPECT_THROW(thresholdFromJson(nlohmann::json{{"lo", 3}, {"hi", 2}}), InputError);
    EXPECT_THROW(thresholdFromJson(nlohmann::json{{"lo", nullptr}, {"hi", 2}}), InputError);
    EXPECT_THROW(thresholdFromJson(nlohmann::json::array({1, 2})), InputError);
}

TEST(Threshold, RegionThreadsAndBorders) {
    std::mt19937 rng(9);
    std::uniform_int_distribution<int> any(0, 255);
    Volume<uint8_t> v({129, 40, 7});
    for (int64_t i = 0; i < v.size(); ++i) v.data()[i] = uint8_t(any(rng));
    const ThresholdInterval t{60, 190};
    const Mask full = classifyThreshold(v, t);
    const VoxelBox box{{1, 3, 2}, {128, 39, 6}};
    const Mask part = classifyThreshold(v, t, box);
    for (int64_t z = 0; z < 7; ++z)
        for (int64_t y = 0; y < 40; ++y)
            for (int64_t x = 0; x < 129; ++x) {
                const bool in = x >= 1 && x < 128 && y >= 3 && y < 39 && z >= 2 && z < 6;
                ASSERT_EQ(part.get(x, y, z), in && full.get(x, y, z));
            }
    EXPECT_THROW(classifyThreshold(v, t, VoxelBox{{0, 0, 0}, {130, 40, 7}}), InputError);
    Mask one, two;
    {
        ThreadLimit limit(1);
        one = classifyThreshold(v, t);
    }
    {
        ThreadLimit limit(2);
        two = classifyThreshold(v, t);
    }
    EXPECT_TRUE(one.sameBits(two));
    EXPECT_TRUE(one.sameBits(classifyThreshold(v, t, std::nullopt, false)));
    // Everything inside: the mask touches every face and the padding stays clear.
    const Mask all = classifyThreshold(v, {0, 255});
    EXPECT_EQ(all.count(), v.size());
    EXPECT_TRUE(paddingClear(all));
    // Empty volume, empty region.
    EXPECT_EQ(classifyThreshold(Volume<uint8_t>({0, 3, 3}), t).count(), 0);
    EXPECT_EQ(classifyThreshold(v, t, VoxelBox{{4, 4, 4}, {4, 10, 5}}).count(), 0);
}

TEST(Threshold, AnyVolumeDispatch) {
    AnyVolume a = Volume<uint16_t>({3, 3, 3}, 500);
    EXPECT_EQ(classifyThreshold(a, {400, 600}).count(), 27);
    AnyVolume rgb = Volume<Rgb8>({3, 3, 3});
    EXPECT_THROW(classifyThreshold(rgb, {0, 1}), InputError);
}

}  // namespace
}  // namespace cryoatlas::segment
