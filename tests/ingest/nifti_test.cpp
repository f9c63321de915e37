// NIfTI-1: hand-built 348-byte headers in both byte orders, every supported datatype, .nii.gz,
// scl_slope/scl_inter, the three orientation methods (sform, qform, pixdim), units, the allowed
// dims, and bad input.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "atlas/core/error.h"
#include "ingest/compression.h"
#include "ingest/nifti.h"
#include "ingest/raw_decode.h"
#include "ingest/reader_test_support.h"
#include "support/test_support.h"

namespace cryoatlas::ingest {
namespace {

using test::TempDir;
using test::writeFile;

template <typename V>
void expectFloat(const AnyVolume& any, const std::vector<V>& expected) {
    expectTyped(any, std::vector<float>(expected.begin(), expected.end()));
}

TEST(Nifti, ReadsEveryDatatypeInBothByteOrders) {
    TempDir dir;
    const auto p = dir / "v.nii";
    for (bool big : {false, true}) {
        NiftiSpec s;
        s.big = big;
        auto read = [&](int16_t datatype, const std::string& data) {
            s.datatype = datatype;
            writeFile(p, niftiHeader(s) + data);
            return readNifti(p);
        };
        const auto u8 = ramp<uint8_t>(24, 0, 11);
        expectTyped(read(2, pack(u8, big)), u8);
        const auto u16 = ramp<uint16_t>(24, 3, 2500);
        expectTyped(read(512, pack(u16, big)), u16);
        const auto s8 = ramp<int8_t>(24, -120, 10);
        expectFloat(read(256, pack(s8, big)), s8);
        const auto s16 = ramp<int16_t>(24, -1000, 87);
        expectFloat(read(4, pack(s16, big)), s16);
        const auto s32 = ramp<int32_t>(24, -100000, 9000);
        expectFloat(read(8, pack(s32, big)), s32);
        const auto u32 = ramp<uint32_t>(24, 0, 170000000);
        expectFloat(read(768, pack(u32, big)), u32);
        const auto f32 = ramp<float>(24, -2.0, 0.125);
        expectFloat(read(16, pack(f32, big)), f32);
        const auto f64 = ramp<double>(24, 100.5, -7.25);
        expectFloat(read(64, pack(f64, big)), f64);
        // RGB24: interleaved triples per voxel.
        const auto bytes = ramp<uint8_t>(72, 1, 3);
        std::vector<Rgb8> rgb;
        for (size_t i = 0; i < bytes.size(); i += 3)
            rgb.push_back({bytes[i], bytes[i + 1], bytes[i + 2]});
        expectTyped(read(128, pack(bytes, big)), rgb);
    }
}

TEST(Nifti, HeaderBuilderWritesRealByteOrders) {
    // sizeof_hdr = 348 = 0x15c, so the helper's headers match real files of either byte order.
    NiftiSpec s;
    EXPECT_EQ(niftiHeader(s).substr(0, 4), std::string("\x5c\x01\x00\x00", 4));
    s.big = true;
    EXPECT_EQ(niftiHeader(s).substr(0, 4), std::string("\x00\x00\x01\x5c", 4));
    // A big-endian int16 volume written byte by byte.
    TempDir dir;
    s.datatype = 4;
    s.dim = {3, 2, 1, 1, 1, 1, 1, 1};
    writeFile(dir / "a.nii", niftiHeader(s) + std::string("\xff\xfe\x01\x02", 4));
    expectFloat(readNifti(dir / "a.nii"), std::vector<int>{-2, 258});
}

TEST(Nifti, ReadsGzippedFiles) {
    TempDir dir;
    for (bool big : {false, true}) {
        NiftiSpec s;
        s.big = big;
        s.datatype = 4;
        const auto s16 = ramp<int16_t>(24, -7, 300);
        writeFile(dir / "v.nii.gz", gzip(niftiHeader(s) + pack(s16, big)));
        expectFloat(readNifti(dir / "v.nii.gz"), s16);
    }
}

TEST(Nifti, AppliesSlopeAndIntercept) {
    TempDir dir;
    const auto u8 = ramp<uint8_t>(24, 0, 10);
    NiftiSpec s;
    s.slope = 0.5f;
    s.inter = -10.0f;
    writeFile(dir / "a.nii", niftiHeader(s) + pack(u8, false));
    std::vector<float> expected;
    for (uint8_t v : u8) expected.push_back(0.5f * float(v) - 10.0f);
    expectTyped(readNifti(dir / "a.nii"), expected);
    // slope 0 and (1, 0) mean "no scaling": the type is kept. NaN (nibabel's "unset") counts
    // as 0, as in nifti1_io.c.
    for (auto [slope, inter] :
         {std::pair{0.0f, 5.0f}, std::pair{1.0f, 0.0f}, std::pair{std::nanf(""), std::nanf("")},
          std::pair{std::nanf(""), 3.0f}}) {
        s.slope = slope;
        s.inter = inter;
        writeFile(dir / "b.nii", niftiHeader(s) + pack(u8, false));
        expectTyped(readNifti(dir / "b.nii"), u8);
    }
}

TEST(Nifti, GeometryFromSformWinsOverQform) {
    TempDir dir;
    NiftiSpec s;
    s.sformCode = 2;
    s.qformCode = 1;
    s.quatern = {0, 0, 1, 99, 99, 99};
    s.srow = {0, -2, 0, 10, 1.5, 0, 0, -5, 0, 0, 3, 7};
    writeFile(dir / "a.nii", niftiHeader(s) + std::string(24, '\1'));
    const Geometry g = geometryOf(readNifti(dir / "a.nii"));
    EXPECT_EQ(g.spacing, glm::dvec3(1.5, 2.0, 3.0));
    EXPECT_EQ(g.origin, glm::dvec3(10, -5, 7));
    EXPECT_EQ(g.direction[0], glm::dvec3(0, 1, 0));
    EXPECT_EQ(g.direction[1], glm::dvec3(-1, 0, 0));
    EXPECT_EQ(g.direction[2], glm::dvec3(0, 0, 1));
}

TEST(Nifti, GeometryFromQuaternionWithQfac) {
    TempDir dir;
    NiftiSpec s;
    s.qformCode = 1;
    const float h = float(std::sqrt(0.5));  // 90 degrees about z: a = d = sqrt(1/2)
    s.quatern = {0, 0, h, 1, 2, 3};
    s.pixdim = {-1, 0.5f, 0.75f, 2, 0, 0, 0, 0};  // qfac = -1 flips the third axis
    writeFile(dir / "a.nii", niftiHeader(s) + std::string(24, '\1'));
    const Geometry g = geometryOf(readNifti(dir / "a.nii"));
    EXPECT_EQ(g.spacing, glm::dvec3(0.5, 0.75, 2.0));
    EXPECT_EQ(g.origin, glm::dvec3(1, 2, 3));
    constexpr double kTol = 1e-6;  // the quaternion is stored as float
    const glm::dvec3 expected[3] = {{0, 1, 0}, {-1, 0, 0}, {0, 0, -1}};
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) EXPECT_NEAR(g.direction[c][r], expected[c][r], kTol);
}

TEST(Nifti, GeometryFromPixdimAloneAndUnits) {
    TempDir dir;
    NiftiSpec s;
    s.pixdim = {1, 0.33f, 0.33f, 1, 0, 0, 0, 0};
    writeFile(dir / "a.nii", niftiHeader(s) + std::string(24, '\1'));
    Geometry g = geometryOf(readNifti(dir / "a.nii"));
    EXPECT_EQ(g.spacing, glm::dvec3(double(0.33f), double(0.33f), 1.0));
    EXPECT_EQ(g.direction, glm::dmat3(1.0));
    EXPECT_EQ(g.origin, glm::dvec3(0.0));
    s.units = 1;  // metres
    s.pixdim = {1, 0.5f, 0.25f, 2, 0, 0, 0, 0};
    writeFile(dir / "b.nii", niftiHeader(s) + std::string(24, '\1'));
    EXPECT_EQ(geometryOf(readNifti(dir / "b.nii")).spacing, glm::dvec3(500, 250, 2000));
    s.units = 3 | 8;  // micrometres (and seconds, which do not matter)
    s.pixdim = {1, 500, 250, 1000, 0, 0, 0, 0};
    writeFile(dir / "c.nii", niftiHeader(s) + std::string(24, '\1'));
    EXPECT_EQ(geometryOf(readNifti(dir / "c.nii")).spacing, glm::dvec3(0.5, 0.25, 1.0));
}

TEST(Nifti, AcceptsTwoDimensionsAndASingletonFourth) {
    TempDir dir;
    NiftiSpec s;
    s.dim = {2, 4, 3, 0, 0, 0, 0, 0};
    s.pixdim = {1, 0.5f, 0.5f, 0, 0, 0, 0, 0};
    writeFile(dir / "a.nii", niftiHeader(s) + std::string(12, '\2'));
    const AnyVolume a = readNifti(dir / "a.nii");
    EXPECT_EQ(dimsOf(a), (Dims{4, 3, 1}));
    EXPECT_EQ(geometryOf(a).spacing, glm::dvec3(0.5, 0.5, 1.0));
    s.dim = {4, 4, 3, 2, 1, 0, 0, 0};
    s.pixdim = {1, 1, 1, 1, 0, 0, 0, 0};
    writeFile(dir / "b.nii", niftiHeader(s) + std::string(24, '\2'));
    EXPECT_EQ(dimsOf(readNifti(dir / "b.nii")), (Dims{4, 3, 2}));
}

void expectInputError(const std::filesystem::path& p, const std::string& needle = "") {
    try {
        readNifti(p);
        ADD_FAILURE() << "no error for " << p;
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(p.filename().string()), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
}

TEST(Nifti, RefusesBadInputWithClearErrors) {
    TempDir dir;
    const auto p = dir / "bad.nii";
    const std::string data(24, '\3');
    auto write = [&](const NiftiSpec& s, const std::string& d) { writeFile(p, niftiHeader(s) + d); };
    NiftiSpec s;
    write(s, data.substr(0, 23));
    expectInputError(p, "23 bytes");
    write(s, data.substr(0, 23));
    expectInputError(p, "24 bytes");
    s.datatype = 16;
    write(s, data);  // 24 bytes where 24 floats (96 bytes) are needed
    expectInputError(p, "96 bytes");
    writeFile(p, niftiHeader(NiftiSpec{}).substr(0, 300));
    expectInputError(p, "header");
    {
        NiftiSpec t;
        t.sizeofHdr = 1234;
        write(t, data);
        expectInputError(p, "348");
        t.sizeofHdr = 540;
        write(t, data);
        expectInputError(p, "NIfTI-2");
    }
    {
        NiftiSpec t;
        t.magic = std::string("ni1\0", 4);
        write(t, data);
        expectInputError(p, ".hdr/.img");
        t.magic = "abcd";
        write(t, data);
        expectInputError(p, "magic");
    }
    for (int16_t dt : {0, 1, 32, 1536, 1792, 2304}) {
        NiftiSpec t;
        t.datatype = dt;
        write(t, data);
        expectInputError(p, "valid:");
    }
    {
        NiftiSpec t;
        t.pixdim[2] = std::nanf("");
        write(t, data);
        expectInputError(p, "pixdim[2]");
        t.pixdim[2] = 0;
        write(t, data);
        expectInputError(p, "pixdim[2]");
        t.pixdim[2] = -1;
        write(t, data);
        expectInputError(p, "pixdim[2]");
    }
    {
        NiftiSpec t;
        t.sformCode = 1;
        t.srow[3] = INFINITY;
        write(t, data);
        expectInputError(p, "srow_x");
        t.srow = {1, 0, 0, 0, 2, 0, 0, 0, 0, 0, 1, 0};  // a singular affine
        write(t, data);
        expectInputError(p);
    }
    {
        NiftiSpec t;
        t.slope = 3e38f;  // 3 * 3e38 overflows float
        write(t, data);
        expectInputError(p, "NaN or infinite");
    }
    {
        NiftiSpec t;
        t.voxOffset = 100;
        write(t, data);
        expectInputError(p, "vox_offset");
        t.voxOffset = 352.5f;
        write(t, data);
        expectInputError(p, "vox_offset");
    }
    for (auto dim : {std::array<int16_t, 8>{3, 4, 0, 2, 1, 1, 1, 1},
                     std::array<int16_t, 8>{3, 4, -3, 2, 1, 1, 1, 1},
                     std::array<int16_t, 8>{1, 24, 1, 1, 1, 1, 1, 1},
                     std::array<int16_t, 8>{4, 4, 3, 1, 2, 1, 1, 1},
                     std::array<int16_t, 8>{9, 4, 3, 2, 1, 1, 1, 1}}) {
        NiftiSpec t;
        t.dim = dim;
        write(t, data + data);
        expectInputError(p, "dim[");
    }
    {
        NiftiSpec t;
        t.datatype = 16;
        write(t, pack(std::vector<float>(24, std::nanf("")), false));
        expectInputError(p, "NaN");
    }
    std::string gz = gzip(niftiHeader(NiftiSpec{}) + data);
    writeFile(dir / "t.nii.gz", gz.substr(0, gz.size() - 10));
    expectInputError(dir / "t.nii.gz", "truncated");
    for (size_t i = 30; i < 40; ++i) gz[i] = char(gz[i] ^ 0x55);
    writeFile(dir / "c.nii.gz", gz);
    expectInputError(dir / "c.nii.gz");
    writeFile(dir / "e.nii", "");
    expectInputError(dir / "e.nii", "header");
    EXPECT_THROW(readNifti(dir / "missing.nii"), NotFoundError);
}

}  // namespace
}  // namespace cryoatlas::ingest
