#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "atlas/core/error.h"
#include "atlas/core/geometry.h"
#include "atlas/core/hash.h"
#include "atlas/core/parallel.h"
#include "atlas/core/text.h"
#include "atlas/core/volume.h"

namespace cryoatlas {
namespace {

TEST(Volume, LayoutIsXFastestWithInt64Strides) {
    Volume<uint16_t> v({4, 3, 2});
    EXPECT_EQ(v.size(), 24);
    EXPECT_EQ(v.strideY(), 4);
    EXPECT_EQ(v.strideZ(), 12);
    v(1, 2, 1) = 7;
    EXPECT_EQ(v.data()[1 + 2 * 4 + 1 * 12], 7);
    EXPECT_EQ(v.slice(1)[1 + 2 * 4], 7);
    EXPECT_TRUE(v.contains(3, 2, 1));
    EXPECT_FALSE(v.contains(4, 0, 0));
    EXPECT_FALSE(v.contains(-1, 0, 0));
}

TEST(Volume, RejectsNegativeOrHugeDims) {
    EXPECT_THROW(Volume<uint8_t>({-1, 2, 2}), UsageError);
    EXPECT_THROW(Volume<uint8_t>({int64_t(1) << 21, int64_t(1) << 21, 2}), UsageError);
}

TEST(Volume, AnyVolumeReportsTypeDimsAndBytes) {
    AnyVolume v = makeVolume(VoxelType::Rgb8, {5, 4, 3});
    EXPECT_EQ(voxelTypeOf(v), VoxelType::Rgb8);
    EXPECT_EQ(dimsOf(v), (Dims{5, 4, 3}));
    EXPECT_EQ(byteCount(v), size_t(5 * 4 * 3 * 3));
    EXPECT_EQ(voxelTypeName(VoxelType::UInt16), "uint16");
    EXPECT_EQ(parseVoxelType("float32"), VoxelType::Float32);
    EXPECT_THROW(parseVoxelType("int8"), InputError);
}

TEST(Geometry, WorldFromVoxelAppliesSpacingOriginDirectionAndRegistration) {
    Geometry g;
    g.spacing = {0.33, 0.33, 1.0};
    g.origin = {1e6, -5.0, 2.0};
    const glm::dvec4 p = g.worldFromVoxel() * glm::dvec4(10, 20, 30, 1);
    EXPECT_DOUBLE_EQ(p.x, 1e6 + 3.3);
    EXPECT_NEAR(p.y, -5.0 + 6.6, 1e-12);
    EXPECT_DOUBLE_EQ(p.z, 32.0);
    g.registration = glm::translate(glm::dmat4(1.0), glm::dvec3(1, 2, 3));
    const glm::dvec4 q = g.worldFromVoxel() * glm::dvec4(0, 0, 0, 1);
    EXPECT_DOUBLE_EQ(q.x, 1e6 + 1);
    const glm::dvec4 back = g.voxelFromWorld() * (g.worldFromVoxel() * glm::dvec4(7, 8, 9, 1));
    EXPECT_NEAR(back.x, 7, 1e-6);
    EXPECT_NEAR(back.z, 9, 1e-9);
}

TEST(Geometry, ValidateRejectsBadSpacing) {
    Geometry g;
    g.spacing = {1, 0, 1};
    EXPECT_THROW(g.validate("test"), InputError);
    g.spacing = {1, std::nan(""), 1};
    EXPECT_THROW(g.validate("test"), InputError);
    g.spacing = {1, 1, 1};
    EXPECT_NO_THROW(g.validate("test"));
}

TEST(Hash, Sha256MatchesKnownVectors) {
    EXPECT_EQ(sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Hash, VolumeHashDependsOnVoxelsTypeAndDimsOnly) {
    AnyVolume a = makeVolume(VoxelType::UInt8, {4, 4, 4});
    AnyVolume b = makeVolume(VoxelType::UInt8, {4, 4, 4});
    geometryOf(b).spacing = {2, 2, 2};
    EXPECT_EQ(hashVolume(a), hashVolume(b));
    std::get<Volume<uint8_t>>(b)(1, 1, 1) = 1;
    EXPECT_NE(hashVolume(a), hashVolume(b));
    EXPECT_NE(hashVolume(makeVolume(VoxelType::UInt8, {4, 4, 4})),
              hashVolume(makeVolume(VoxelType::UInt8, {8, 4, 2})));
}

TEST(Parallel, ReductionIsIndependentOfThreadCount) {
    auto sum = [](bool threaded) {
        return parallelReduce(int64_t(0), int64_t(1000000), int64_t(4096), 0.0,
                              [](int64_t b, int64_t e) {
                                  double s = 0;
                                  for (int64_t i = b; i < e; ++i) s += 1.0 / double(i + 1);
                                  return s;
                              },
                              [](double a, double p) { return a + p; }, threaded);
    };
    const double serial = sum(false);
    double threaded;
    {
        ThreadLimit two(2);
        threaded = sum(true);
    }
    EXPECT_EQ(serial, threaded);  // bit-identical, not merely close
}

TEST(Text, ParsesStrictNumbers) {
    EXPECT_DOUBLE_EQ(text::parseDouble(" 0.33 ", "x"), 0.33);
    EXPECT_THROW(text::parseDouble("nan", "x"), InputError);
    EXPECT_THROW(text::parseDouble("inf", "x"), InputError);
    EXPECT_THROW(text::parseDouble("1.5mm", "x"), InputError);
    EXPECT_EQ(text::parseInt("42", "n", 0, 100), 42);
    EXPECT_THROW(text::parseInt("420", "n", 0, 100), InputError);
    const glm::dvec3 v = text::parseVec3("0.33,0.33,1", "--spacing");
    EXPECT_DOUBLE_EQ(v.z, 1.0);
    EXPECT_THROW(text::parseVec3("1,2", "--spacing"), InputError);
    EXPECT_EQ(text::split("a, b,,c", ", ").size(), 3u);
}

}  // namespace
}  // namespace cryoatlas
