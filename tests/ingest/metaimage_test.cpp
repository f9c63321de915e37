// MetaImage: .mhd with .raw and .zraw data files, .mha with LOCAL data, every element type, both
// byte orders, 1 and 3 channels, the geometry fields, and bad input. Plus the real frog label
// volume from VTK's data when it is present.
#include <gtest/gtest.h>

#include <array>

#include "atlas/core/error.h"
#include "ingest/compression.h"
#include "ingest/metaimage.h"
#include "ingest/raw_decode.h"
#include "ingest/reader_test_support.h"
#include "support/test_support.h"

namespace cryoatlas::ingest {
namespace {

using test::TempDir;
using test::writeFile;

// A zlib stream (as ITK writes .zraw) of stored deflate blocks, with its Adler-32 checksum.
std::string zlibStored(const std::string& data) {
    std::string z = "\x78\x01";
    size_t pos = 0;
    do {
        const size_t n = std::min<size_t>(data.size() - pos, 65535);
        z += char(pos + n == data.size() ? 1 : 0);
        z += char(n & 0xff);
        z += char(n >> 8);
        z += char(~n & 0xff);
        z += char((~n >> 8) & 0xff);
        z += data.substr(pos, n);
        pos += n;
    } while (pos < data.size());
    uint32_t a = 1, b = 0;
    for (unsigned char c : data) {
        a = (a + c) % 65521;
        b = (b + a) % 65521;
    }
    const uint32_t adler = (b << 16) | a;
    for (int s = 24; s >= 0; s -= 8) z += char(adler >> s);
    return z;
}

// Header of a 4x3x2 volume; `extra` lines go before ElementDataFile.
std::string header(const std::string& type, const std::string& dataFile,
                   const std::string& extra = "") {
    return "ObjectType = Image\nNDims = 3\nBinaryData = True\nDimSize = 4 3 2\nElementType = " +
           type + "\n" + extra + "ElementDataFile = " + dataFile + "\n";
}

template <typename V>
void expectFloat(const AnyVolume& any, const std::vector<V>& expected) {
    std::vector<float> f(expected.begin(), expected.end());
    expectTyped(any, f);
}

TEST(MetaImage, ReadsEveryElementTypeInBothByteOrders) {
    TempDir dir;
    const auto mhd = dir / "v.mhd";
    for (bool big : {false, true}) {
        const std::string msb =
            std::string("BinaryDataByteOrderMSB = ") + (big ? "True" : "False") + "\n";
        auto check = [&](const std::string& type, const std::string& raw) {
            writeFile(dir / "v.raw", raw);
            writeFile(mhd, header(type, "v.raw", msb));
            return readMetaImage(mhd);
        };
        const auto u8 = ramp<uint8_t>(24, 0, 10);
        expectTyped(check("MET_UCHAR", pack(u8, big)), u8);
        const auto u16 = ramp<uint16_t>(24, 1, 2700);
        expectTyped(check("MET_USHORT", pack(u16, big)), u16);
        const auto s8 = ramp<int8_t>(24, -100, 9);
        expectFloat(check("MET_CHAR", pack(s8, big)), s8);
        const auto s16 = ramp<int16_t>(24, -1024, 100);
        expectFloat(check("MET_SHORT", pack(s16, big)), s16);
        const auto s32 = ramp<int32_t>(24, -70000, 6000);
        expectFloat(check("MET_INT", pack(s32, big)), s32);
        expectFloat(check("MET_LONG", pack(s32, big)), s32);
        const auto u32 = ramp<uint32_t>(24, 0, 100000);
        expectFloat(check("MET_UINT", pack(u32, big)), u32);
        const auto f32 = ramp<float>(24, -3.5, 0.25);
        expectFloat(check("MET_FLOAT", pack(f32, big)), f32);
        const auto f64 = ramp<double>(24, 1e-3, 2.5);
        expectFloat(check("MET_DOUBLE", pack(f64, big)), f64);
    }
}

TEST(MetaImage, ReadsCompressedZrawAsZlibOrGzip) {
    TempDir dir;
    const auto s16 = ramp<int16_t>(24, -500, 37);
    const std::string raw = pack(s16, true);
    writeFile(dir / "v.zraw", zlibStored(raw));
    writeFile(dir / "v.mhd",
              header("MET_SHORT", "v.zraw",
                     "BinaryDataByteOrderMSB = true\nCompressedData = TRUE\nCompressedDataSize = " +
                         std::to_string(zlibStored(raw).size()) + "\n"));
    expectFloat(readMetaImage(dir / "v.mhd"), s16);
    // Without CompressedDataSize, and as gzip (inflate detects either).
    writeFile(dir / "g.zraw", gzip(raw));
    writeFile(dir / "g.mhd", header("MET_SHORT", "g.zraw",
                                    "BinaryDataByteOrderMSB = True\nCompressedData = True\n"));
    expectFloat(readMetaImage(dir / "g.mhd"), s16);
    // A stale CompressedDataSize (as in VTK's frog labels) does not matter: the stream's own
    // end marker and checksum decide.
    writeFile(
        dir / "s.mhd",
        header("MET_SHORT", "g.zraw",
               "BinaryDataByteOrderMSB = True\nCompressedData = True\nCompressedDataSize = 3\n"));
    expectFloat(readMetaImage(dir / "s.mhd"), s16);
}

TEST(MetaImage, ReadsLocalDataRawAndCompressed) {
    TempDir dir;
    const auto u16 = ramp<uint16_t>(24, 5, 1000);
    const std::string raw = pack(u16, false);
    writeFile(dir / "a.mha", header("MET_USHORT", "LOCAL") + raw);
    expectTyped(readMetaImage(dir / "a.mha"), u16);
    const std::string z = zlibStored(raw);
    writeFile(
        dir / "b.mha",
        header("MET_USHORT", "LOCAL",
               "CompressedData = True\nCompressedDataSize = " + std::to_string(z.size()) + "\n") +
            z);
    expectTyped(readMetaImage(dir / "b.mha"), u16);
    // CRLF line ends.
    std::string h = header("MET_USHORT", "LOCAL"), crlf;
    for (char c : h) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    writeFile(dir / "c.mha", crlf + raw);
    expectTyped(readMetaImage(dir / "c.mha"), u16);
}

TEST(MetaImage, ReadsThreeChannelsAsRgb) {
    TempDir dir;
    const auto bytes = ramp<uint8_t>(72, 0, 3);
    std::vector<Rgb8> rgb;
    for (size_t i = 0; i < bytes.size(); i += 3)
        rgb.push_back({bytes[i], bytes[i + 1], bytes[i + 2]});
    for (const std::string type : {"MET_UCHAR", "MET_UCHAR_ARRAY"}) {
        writeFile(dir / "a.mha",
                  header(type, "LOCAL", "ElementNumberOfChannels = 3\n") + pack(bytes, false));
        const AnyVolume v = readMetaImage(dir / "a.mha");
        EXPECT_EQ(dimsOf(v), (Dims{4, 3, 2}));
        expectTyped(v, rgb);
    }
}

TEST(MetaImage, ReadsGeometry) {
    TempDir dir;
    const auto u8 = ramp<uint8_t>(24, 0, 1);
    writeFile(dir / "a.mha",
              header("MET_UCHAR", "LOCAL",
                     "ElementSpacing = 0.33 0.5 1.25\nOffset = -10 20.5 1e3\n"
                     "TransformMatrix = 0 1 0 -1 0 0 0 0 1\nCenterOfRotation = 0 0 0\n"
                     "AnatomicalOrientation = RAI\n") +
                  pack(u8, false));
    const Geometry g = geometryOf(readMetaImage(dir / "a.mha"));
    EXPECT_EQ(g.spacing, glm::dvec3(0.33, 0.5, 1.25));
    EXPECT_EQ(g.origin, glm::dvec3(-10, 20.5, 1000));
    // The matrix's values are the index axes' directions one after another.
    EXPECT_EQ(g.direction[0], glm::dvec3(0, 1, 0));
    EXPECT_EQ(g.direction[1], glm::dvec3(-1, 0, 0));
    EXPECT_EQ(g.direction[2], glm::dvec3(0, 0, 1));
    // Origin and Position are aliases of Offset.
    for (const std::string key : {"Origin", "Position"}) {
        writeFile(dir / "b.mha",
                  header("MET_UCHAR", "LOCAL", key + " = 1 2 3\n") + pack(u8, false));
        EXPECT_EQ(geometryOf(readMetaImage(dir / "b.mha")).origin, glm::dvec3(1, 2, 3));
    }
}

TEST(MetaImage, ReadsTwoDimensionalImages) {
    TempDir dir;
    const auto u8 = ramp<uint8_t>(12, 0, 1);
    writeFile(dir / "a.mha",
              "NDims = 2\nDimSize = 4 3\nElementSpacing = 0.5 0.25\nOffset = 1 2\n"
              "TransformMatrix = 1 0 0 1\nElementType = MET_UCHAR\n"
              "ElementDataFile = LOCAL\n" +
                  pack(u8, false));
    const AnyVolume v = readMetaImage(dir / "a.mha");
    EXPECT_EQ(dimsOf(v), (Dims{4, 3, 1}));
    EXPECT_EQ(geometryOf(v).spacing, glm::dvec3(0.5, 0.25, 1.0));
    EXPECT_EQ(geometryOf(v).origin, glm::dvec3(1, 2, 0));
    expectTyped(v, u8);
}

TEST(MetaImage, HeaderSizeSkipsOrTakesTheEnd) {
    TempDir dir;
    const auto u8 = ramp<uint8_t>(24, 9, 1);
    writeFile(dir / "v.raw", std::string(100, '#') + pack(u8, false));
    writeFile(dir / "a.mhd", header("MET_UCHAR", "v.raw", "HeaderSize = -1\n"));
    expectTyped(readMetaImage(dir / "a.mhd"), u8);
    writeFile(dir / "b.mhd", header("MET_UCHAR", "v.raw", "HeaderSize = 100\n"));
    expectTyped(readMetaImage(dir / "b.mhd"), u8);
}

void expectInputError(const std::filesystem::path& p, const std::string& needle = "") {
    try {
        readMetaImage(p);
        ADD_FAILURE() << "no error for " << p;
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(p.filename().string()), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
}

TEST(MetaImage, RefusesBadInputWithClearErrors) {
    TempDir dir;
    const auto mhd = dir / "bad.mhd";
    const std::string raw = pack(ramp<uint16_t>(24, 0, 1), false);
    writeFile(dir / "v.raw", raw.substr(0, 47));
    writeFile(mhd, header("MET_USHORT", "v.raw"));
    expectInputError(mhd, "47 bytes");
    writeFile(dir / "v.raw", raw + "xy");
    expectInputError(mhd, "50 bytes");  // too many bytes for a detached raw file
    writeFile(dir / "v.raw", raw);
    writeFile(mhd, header("MET_QUATERNION", "v.raw"));
    expectInputError(mhd, "MET_UCHAR");
    writeFile(mhd, header("MET_USHORT", "v.raw", "ElementSpacing = 1 NaN 1\n"));
    expectInputError(mhd, "ElementSpacing");
    writeFile(mhd, header("MET_USHORT", "v.raw", "ElementSpacing = 1 1\n"));
    expectInputError(mhd, "ElementSpacing");
    writeFile(mhd, header("MET_USHORT", "v.raw", "ElementSpacing = 1 -1 1\n"));
    expectInputError(mhd, "spacing");
    writeFile(mhd, header("MET_USHORT", "v.raw", "Offset = 1 inf 1\n"));
    expectInputError(mhd, "Offset");
    writeFile(mhd, header("MET_USHORT", "v.raw", "TransformMatrix = 1 0 0 1 0 0 0 0 1\n"));
    expectInputError(mhd, "directions");  // singular
    writeFile(mhd, header("MET_USHORT", "v.raw", "BinaryDataByteOrderMSB = Maybe\n"));
    expectInputError(mhd, "True, False");
    writeFile(mhd, header("MET_USHORT", "v.raw", "ElementNumberOfChannels = 2\n"));
    expectInputError(mhd, "channels");
    writeFile(mhd, header("MET_SHORT", "v.raw", "ElementNumberOfChannels = 3\n"));
    expectInputError(mhd, "8-bit");
    writeFile(mhd,
              "NDims = 3\nDimSize = 4 0 2\nElementType = MET_UCHAR\nElementDataFile = v.raw\n");
    expectInputError(mhd, "DimSize");
    writeFile(mhd,
              "NDims = 4\nDimSize = 4 3 2 1\nElementType = MET_UCHAR\nElementDataFile = v.raw\n");
    expectInputError(mhd, "NDims");
    writeFile(mhd, "NDims = 3\nDimSize = 4 3 2\nElementType = MET_UCHAR\n");
    expectInputError(mhd, "ElementDataFile");
    writeFile(mhd, "NDims = 3\nDimSize = 4 3 2\nElementDataFile = v.raw\n");
    expectInputError(mhd, "ElementType");
    writeFile(mhd,
              "NDims = 3\nDimSize = 4 3 2\nBinaryData = False\nElementType = MET_USHORT\n"
              "ElementDataFile = v.raw\n");
    expectInputError(mhd, "ASCII");
    writeFile(mhd, header("MET_USHORT", "v%03d.raw 1 10 1"));
    expectInputError(mhd, "not supported");
    writeFile(mhd, "this is not a header\n");
    expectInputError(mhd, "Key = Value");

    // Compressed data: corrupt, truncated, or shorter than CompressedDataSize says.
    std::string z = gzip(raw);
    writeFile(dir / "v.zraw", z.substr(0, z.size() / 2));
    writeFile(mhd, header("MET_USHORT", "v.zraw", "CompressedData = True\n"));
    expectInputError(mhd, "truncated");
    z[15] = char(z[15] ^ 0x3c);
    z[16] = char(z[16] ^ 0x3c);
    writeFile(dir / "v.zraw", z);
    expectInputError(mhd);
    writeFile(dir / "v.zraw", gzip(raw) + "junk");
    expectInputError(mhd, "trailing");
    writeFile(dir / "v.zraw", gzip(raw + raw));
    writeFile(mhd, header("MET_USHORT", "v.zraw", "CompressedData = True\n"));
    expectInputError(mhd, "48");

    writeFile(mhd, header("MET_USHORT", "missing.raw"));
    EXPECT_THROW(readMetaImage(mhd), NotFoundError);
    writeFile(dir / "short.mha", header("MET_USHORT", "LOCAL") + raw.substr(0, 10));
    expectInputError(dir / "short.mha", "10 bytes");
}

TEST(MetaImage, ReadsTheRealFrogLabels) {
    CRYOATLAS_REQUIRE_REAL_DATA("frog/labels");
    const AnyVolume any = readMetaImage(dataDir / "frogtissue.mhd");
    ASSERT_EQ(voxelTypeOf(any), VoxelType::UInt8);
    const auto& v = std::get<Volume<uint8_t>>(any);
    EXPECT_EQ(v.dims(), (Dims{500, 470, 136}));
    EXPECT_EQ(v.geometry().spacing, glm::dvec3(1.0, 1.0, 1.5));
    EXPECT_EQ(v.geometry().origin, glm::dvec3(0.0));
    std::array<int64_t, 256> count{};
    for (int64_t i = 0; i < v.size(); ++i) ++count[v.data()[i]];
    EXPECT_GT(count[0], 0);
    for (int label = 1; label <= 15; ++label) EXPECT_GT(count[size_t(label)], 0) << label;
}

}  // namespace
}  // namespace cryoatlas::ingest
