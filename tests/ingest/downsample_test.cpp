#include <gtest/gtest.h>

#include "atlas/core/error.h"
#include "ingest/downsample.h"

namespace cryoatlas::ingest {
namespace {

TEST(Downsample, AveragesBlocksExactlyWithRoundHalfUp) {
    Volume<uint8_t> v({6, 3, 2});
    for (int64_t z = 0; z < 2; ++z)
        for (int64_t y = 0; y < 3; ++y)
            for (int64_t x = 0; x < 6; ++x) v(x, y, z) = uint8_t(x + 10 * y + 100 * z);
    const auto out = std::get<Volume<uint8_t>>(downsample(AnyVolume(v), {3, 3, 1}, false));
    ASSERT_EQ(out.dims(), (Dims{2, 1, 2}));
    // Block x 0..2, y 0..2: mean of x is 1, of 10y is 10 -> 11; second block x 3..5 -> 14.
    EXPECT_EQ(out(0, 0, 0), 11);
    EXPECT_EQ(out(1, 0, 0), 14);
    EXPECT_EQ(out(0, 0, 1), 111);
    Volume<uint8_t> h({2, 1, 1});
    h(0, 0, 0) = 1;
    h(1, 0, 0) = 2;  // mean 1.5 rounds up to 2
    EXPECT_EQ(std::get<Volume<uint8_t>>(downsample(AnyVolume(h), {2, 1, 1}))(0, 0, 0), 2);
}

TEST(Downsample, UpdatesSpacingAndOriginSoWorldPositionsHold) {
    Geometry g;
    g.spacing = {0.33, 0.33, 1.0};
    g.origin = {10, 20, 30};
    AnyVolume v = makeVolume(VoxelType::Rgb8, {9, 9, 4}, g);
    const AnyVolume out = downsample(v, {3, 3, 1});
    const Geometry& og = geometryOf(out);
    EXPECT_NEAR(og.spacing.x, 0.99, 1e-12);
    EXPECT_NEAR(og.spacing.z, 1.0, 1e-12);
    // Output voxel 0 is the centre of input voxels 0..2: input voxel 1.
    EXPECT_NEAR(og.origin.x, 10.33, 1e-12);
    EXPECT_NEAR(og.origin.z, 30.0, 1e-12);
    const glm::dvec4 a = og.worldFromVoxel() * glm::dvec4(2, 1, 3, 1);
    const glm::dvec4 b = g.worldFromVoxel() * glm::dvec4(7, 4, 3, 1);
    EXPECT_NEAR(a.x, b.x, 1e-9);
    EXPECT_NEAR(a.y, b.y, 1e-9);
}

TEST(Downsample, ColourAndFloatAndWideTypes) {
    Volume<Rgb8> c({2, 2, 1});
    c(0, 0, 0) = {0, 100, 255};
    c(1, 0, 0) = {1, 100, 255};
    c(0, 1, 0) = {2, 101, 255};
    c(1, 1, 0) = {3, 101, 251};
    const auto oc = std::get<Volume<Rgb8>>(downsample(AnyVolume(c), {2, 2, 1}));
    EXPECT_EQ(oc(0, 0, 0), (Rgb8{2, 101, 254}));  // 1.5 -> 2, 100.5 -> 101, 254
    Volume<float> f({2, 1, 2}, 0.25f);
    f(1, 0, 1) = 1.25f;
    const auto of = std::get<Volume<float>>(downsample(AnyVolume(f), {2, 1, 2}));
    EXPECT_FLOAT_EQ(of(0, 0, 0), 0.5f);
    Volume<uint16_t> w({2, 1, 1});
    w(0, 0, 0) = 65535;
    w(1, 0, 0) = 65534;
    EXPECT_EQ(std::get<Volume<uint16_t>>(downsample(AnyVolume(w), {2, 1, 1}))(0, 0, 0), 65535);
}

TEST(Downsample, DropsIncompleteEdgeBlocksAndRejectsBadBlocks) {
    AnyVolume v = makeVolume(VoxelType::UInt8, {10, 7, 3});
    EXPECT_EQ(dimsOf(downsample(v, {3, 3, 1})), (Dims{3, 2, 3}));
    EXPECT_THROW(downsample(v, {0, 1, 1}), UsageError);
    EXPECT_THROW(downsample(v, {1, 1, 4}), UsageError);
}

TEST(Downsample, ThreadingDoesNotChangeTheResult) {
    Volume<Rgb8> v({64, 48, 20});
    for (int64_t i = 0; i < v.size(); ++i)
        v.data()[i] = Rgb8{uint8_t(i * 7), uint8_t(i * 13), uint8_t(i * 31)};
    EXPECT_EQ(std::get<Volume<Rgb8>>(downsample(AnyVolume(v), {3, 3, 2}, false)),
              std::get<Volume<Rgb8>>(downsample(AnyVolume(v), {3, 3, 2}, true)));
}

}  // namespace
}  // namespace cryoatlas::ingest
