#include <gtest/gtest.h>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "ingest/slice_stack.h"
#include "support/test_support.h"

namespace cryoatlas::ingest {
namespace {

namespace fs = std::filesystem;

template <typename T>
Volume<T> pattern(const Dims& d) {
    Volume<T> v(d);
    for (int64_t i = 0; i < v.size(); ++i) {
        if constexpr (std::is_same_v<T, Rgb8>)
            v.data()[i] = Rgb8{uint8_t(i), uint8_t(i * 3), uint8_t(255 - i)};
        else
            v.data()[i] = T(i * 37);
    }
    return v;
}

TEST(SliceStack, RoundTripsRgbGreyAnd16Bit) {
    test::TempDir dir;
    const Dims d{13, 7, 12};  // 12 slices: names 0000..0011
    const AnyVolume rgb = pattern<Rgb8>(d), grey = pattern<uint8_t>(d), wide = pattern<uint16_t>(d);
    writeSliceStack(rgb, dir / "rgb");
    writeSliceStack(grey, dir / "grey");
    writeSliceStack(wide, dir / "wide");
    EXPECT_EQ(hashVolume(readSliceStack(listSliceFiles({(dir / "rgb").string()}))),
              hashVolume(rgb));
    EXPECT_EQ(hashVolume(readSliceStack(listSliceFiles({(dir / "grey").string()}))),
              hashVolume(grey));
    const AnyVolume w = readSliceStack(listSliceFiles({(dir / "wide").string()}));
    EXPECT_EQ(voxelTypeOf(w), VoxelType::UInt16);
    EXPECT_EQ(hashVolume(w), hashVolume(wide));
}

TEST(SliceStack, NaturalOrderGlobAndSkip) {
    test::TempDir dir;
    // Slices named 1..12 without padding; each slice's value is its number.
    for (int n = 1; n <= 12; ++n) {
        Volume<uint8_t> s({4, 3, 1}, uint8_t(n));
        writeSliceImage(AnyVolume(s), 0, dir / (std::to_string(n) + ".png"));
    }
    test::writeFile(dir / "notes.txt", "not an image");
    auto files = listSliceFiles({dir.path().string()}, {"5.png", "7"});
    ASSERT_EQ(files.size(), 10u);
    const auto v = std::get<Volume<uint8_t>>(readSliceStack(files));
    const std::vector<int> expect = {1, 2, 3, 4, 6, 8, 9, 10, 11, 12};
    for (size_t z = 0; z < expect.size(); ++z) EXPECT_EQ(v(0, 0, int64_t(z)), expect[z]) << z;
    EXPECT_EQ(listSliceFiles({(dir / "1*.png").string()}).size(), 4u);  // 1, 10, 11, 12
    EXPECT_THROW(listSliceFiles({dir.path().string()}, {"99.png"}), InputError);
    EXPECT_THROW(listSliceFiles({(dir / "*.tif").string()}), InputError);
    EXPECT_THROW(listSliceFiles({(dir / "nothing-here").string()}), InputError);
}

TEST(SliceStack, MismatchedSliceIsNamedInTheError) {
    test::TempDir dir;
    writeSliceImage(AnyVolume(Volume<uint8_t>({8, 8, 1})), 0, dir / "1.png");
    writeSliceImage(AnyVolume(Volume<uint8_t>({8, 8, 1})), 0, dir / "2.png");
    writeSliceImage(AnyVolume(Volume<uint8_t>({8, 9, 1})), 0, dir / "3.png");
    writeSliceImage(AnyVolume(Volume<Rgb8>({8, 8, 1})), 0, dir / "4.png");
    try {
        readSliceStack(listSliceFiles({dir.path().string()}, {"4"}));
        FAIL() << "expected an error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("3.png"), std::string::npos) << e.what();
    }
    try {
        readSliceStack(listSliceFiles({dir.path().string()}, {"3"}));
        FAIL() << "expected an error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("4.png"), std::string::npos) << e.what();
    }
}

TEST(SliceStack, TruncatedOrCorruptImagesGiveInputErrors) {
    test::TempDir dir;
    writeSliceImage(AnyVolume(pattern<Rgb8>({64, 64, 1})), 0, dir / "1.png");
    const std::string bytes = test::readFile(dir / "1.png");
    test::writeFile(dir / "2.png", bytes.substr(0, bytes.size() / 2));
    EXPECT_THROW(readSliceStack(listSliceFiles({dir.path().string()})), InputError);
    test::writeFile(dir / "2.png", "this is not a png");
    EXPECT_THROW(readSliceStack(listSliceFiles({dir.path().string()})), InputError);
}

TEST(SliceStack, ThreadedAndSerialReadsAgree) {
    test::TempDir dir;
    writeSliceStack(AnyVolume(pattern<Rgb8>({31, 17, 9})), dir.path());
    const auto files = listSliceFiles({dir.path().string()});
    EXPECT_EQ(hashVolume(readSliceStack(files, Progress::none(), false)),
              hashVolume(readSliceStack(files, Progress::none(), true)));
}

TEST(SliceStack, RealFrogColourStackSkipsTheSecondShot) {
    CRYOATLAS_REQUIRE_REAL_DATA("frog/color");
    const auto files = listSliceFiles({dataDir.string()}, {"15.png"});
    ASSERT_EQ(files.size(), 136u);
    EXPECT_EQ(files.front().filename(), "0.png");
    EXPECT_EQ(files[14].filename(), "14.png");
    EXPECT_EQ(files[15].filename(), "16.png");
    const AnyVolume v = readSliceStack(files);
    EXPECT_EQ(voxelTypeOf(v), VoxelType::Rgb8);
    EXPECT_EQ(dimsOf(v), (Dims{640, 482, 136}));
}

TEST(SliceStack, RealVisibleHumanCtHead) {
    CRYOATLAS_REQUIRE_REAL_DATA("vhf-ct-head");
    const auto files = listSliceFiles({(dataDir / "texture-*.png").string()});
    ASSERT_EQ(files.size(), 234u);
    EXPECT_EQ(files[2].filename(), "texture-2.png");
    const AnyVolume v = readSliceStack(files);
    EXPECT_EQ(voxelTypeOf(v), VoxelType::UInt8);
    EXPECT_EQ(dimsOf(v), (Dims{512, 512, 234}));
}

}  // namespace
}  // namespace cryoatlas::ingest
