#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <openvdb/io/File.h>
#include <zlib.h>
#include <zstd.h>
#include <glm/gtc/matrix_transform.hpp>

#include "atlas/core/chunked_zstd.h"
#include "atlas/core/error.h"
#include "atlas/core/mask.h"
#include "atlas/core/mask_grid.h"
#include "atlas/core/parallel.h"
#include "support/mask_support.h"
#include "support/test_support.h"

namespace cryoatlas {
namespace {

namespace fs = std::filesystem;

// World positions near 1e6 mm carry ~1e-10 mm of double rounding; OpenVDB and glm sum the same
// terms in a different order, so allow a few ulps of that magnitude.
constexpr double kWorldToleranceMm = 1e-8;

using test::randomMask;

bool insideSphere(const glm::dvec3& c, double r, int64_t x, int64_t y, int64_t z) {
    const glm::dvec3 d = glm::dvec3(double(x), double(y), double(z)) - c;
    return glm::dot(d, d) <= r * r;
}

Mask sphereMask(const Dims& dims, const glm::dvec3& c, double r) {
    Mask m(dims);
    test::paintSphere(m, c, r);
    return m;
}

void expectRoundTrip(const Mask& m, const std::string& what) {
    for (bool threaded : {false, true}) {
        const auto grid = gridFromMask(m, threaded);
        EXPECT_EQ(int64_t(grid->activeVoxelCount()), m.count()) << what;
        // Voxel by voxel through OpenVDB's accessor, so a layout error that maskFromGrid would
        // undo cannot hide (small masks only).
        if (voxelCount(m.dims()) <= 2'000'000) {
            auto acc = grid->getConstAccessor();
            int64_t wrong = 0;
            for (int64_t z = 0; z < m.dim(2); ++z)
                for (int64_t y = 0; y < m.dim(1); ++y)
                    for (int64_t x = 0; x < m.dim(0); ++x)
                        wrong +=
                            acc.isValueOn(openvdb::Coord(int(x), int(y), int(z))) != m.get(x, y, z);
            EXPECT_EQ(wrong, 0) << what;
        }
        const Mask back = maskFromGrid(*grid, m.dims(), m.geometry(), threaded);
        EXPECT_TRUE(back.sameBits(m)) << what << (threaded ? " threaded" : " serial");
        EXPECT_EQ(back.geometry(), m.geometry()) << what;
    }
}

std::string readFile(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

void writeFile(const fs::path& p, const std::string& bytes) {
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), std::streamsize(bytes.size()));
}

// Test-side gunzip of one member (zlib directly, independent of the code under test).
std::string gunzipBytes(const std::string& in) {
    z_stream z{};
    EXPECT_EQ(inflateInit2(&z, 15 + 16), Z_OK);
    std::string out(in.size() * 64 + 1024, '\0');
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
    z.avail_in = uInt(in.size());
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = uInt(out.size());
    EXPECT_EQ(inflate(&z, Z_FINISH), Z_STREAM_END);
    out.resize(z.total_out);
    inflateEnd(&z);
    return out;
}

// Test-side gzip of a whole stream as one member (zlib directly): a blob of the old form.
std::string gzipBytes(const std::string& in, int level) {
    z_stream z{};
    EXPECT_EQ(deflateInit2(&z, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY), Z_OK);
    std::string out(deflateBound(&z, uLong(in.size())) + 64, '\0');
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
    z.avail_in = uInt(in.size());
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = uInt(out.size());
    EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
}

// Test-side zstd decoding of the whole file, as `zstd -dc` does it (libzstd directly: it skips
// the index, a skippable frame, and concatenates the frames' contents).
std::string zstdDecompressBytes(const std::string& in) {
    std::string out(in.size() * 64 + (size_t(4) << 20), '\0');
    const size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    EXPECT_FALSE(ZSTD_isError(n)) << ZSTD_getErrorName(n);
    out.resize(ZSTD_isError(n) ? 0 : n);
    return out;
}

uint32_t u32At(const std::string& b, size_t at) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t(b[at + size_t(i)])) << (8 * i);
    return v;
}

// End offsets of the zstd frames of a blob, from its index (layout in chunked_zstd.h).
std::vector<size_t> frameEnds(const std::string& blob) {
    const size_t payload = u32At(blob, 4), frames = u32At(blob, 8 + 24);
    std::vector<size_t> ends;
    size_t at = 8 + payload;
    for (size_t i = 0; i < frames; ++i) ends.push_back(at += u32At(blob, 8 + 28 + 8 * i));
    return ends;
}

std::string fromHex(const std::string& hex) {
    std::string out;
    for (size_t i = 0; i + 1 < hex.size(); i += 2)
        out.push_back(char(std::stoi(hex.substr(i, 2), nullptr, 16)));
    return out;
}

// A blob written by the writer before the zstd container (a one-member .vdb.gz from the
// parallel deflate at level 9), kept byte for byte: the mask of oldBlobMask() with metadata
// {"cryoatlas:entry": "old_blob"}.
const char* const kOldGzipBlobHex =
    "1f8b0800000000000203ed94bf6fd34014c79d266d2c548811030b523a2305b5495a288b23c4ca444162b22e"
    "ce055975ec123b2199927f858d85ff211b2b2b9b1724462f4819a284f76c9fe318dafc5425c4fbb4a7effd78"
    "f79eeff2ee1dbd78f956023c6877a490cc53c61be70dbd5caa9c96f5d2b3fa49b574ae378f4b279532e3ecf4"
    "ecb8d96c64c0b0004d6ff76de69acc79ce2db7dd3f8029c76d1bd67b197ab6d9d0eaa65d47e31cb416732e71"
    "d3459b730d07daa956d52a18f45314bcfa38d4cf4f42dd839687b68fb1208c338f80d31debd2b23f5a77a1db"
    "344caed5eb760f3cf7d0bccbf58a71089d87d01e40bb0f2d6569580b96fb5144fc604558ea76ebaacd1dc7b0"
    "ad7970f4c374d7e8f2a32e333bdcb927cc5bbca5d5fb2e77d09961b96755bc0aef4b2e384fecb56bf7b809be"
    "3b96bb60f8fd203c389a5bacc5e721c50de2315eebcce4176d66392673f92b76156e7a378a6eb116ea61a49e"
    "1aeacf48a525f352ed4dc02f75d14ea93dfafa01fe27d1f85ba4be1adaff88e73392c8266991f49820088220"
    "088220088220088220088220088220088220887f902cfc2d5bcf2e59cfd13512c4ffc07014c8c8f303f1c7e3"
    "35cb4d3e907ca11848515557dde901181c42fabe3794c6087656a400607008592c16b2928a60273cc60443f8"
    "e309e8d01b878ac36942a3796117efc3630c3044511d80660b6aa8389c25349a1776e1be090207994ca7a063"
    "7f3a0d3ad7aab013fb06081c64309b81aac5d92ce85cabc24eec13f7334aa997d2f47a9a7c4a0b294daf2789"
    "f328caab38cf5624cea328afe23c5b01914722af449ead8ac823915722cf6e81bddb7fbfabbd65790d2f37bd"
    "6b79cd2fbae18d07bee479ba6dfcdee53f536fe3b72f27ee6bdb3a90389fb46d4d9017ef6babfa803e941dd5"
    "0ae14bde41dd5076584394c4f76d5b4f92e7dbb6b6287ff91d37ad334aa2fd06a946e380a82e0000";

Mask oldBlobMask() {
    Mask m({24, 20, 18});
    test::paintSphere(m, {11.5, 9.25, 8.0}, 7.5);
    m.set(23, 19, 17, true);
    m.geometry().spacing = {0.5, 0.75, 2.0};
    m.geometry().origin = {-100.0, 20.0, 3.5};
    return m;
}

class MaskGridFiles : public ::testing::Test {
protected:
    void SetUp() override {
        mDir = fs::temp_directory_path() /
               ("cryoatlas_mask_grid_" +
                std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(mDir);
        fs::create_directories(mDir);
    }
    void TearDown() override { fs::remove_all(mDir); }
    fs::path mDir;
};

TEST(MaskGrid, RoundTripsRandomMasksOfAwkwardDims) {
    const Dims shapes[] = {{1, 1, 1},    {7, 9, 5},    {8, 8, 8},       {63, 65, 17},
                           {64, 64, 64}, {65, 1, 130}, {129, 130, 131}, {200, 3, 70}};
    uint64_t seed = 1;
    for (const Dims& d : shapes)
        for (double density : {0.02, 0.5, 0.98})
            expectRoundTrip(randomMask(d, density, seed++),
                            formatDims(d) + " density " + std::to_string(density));
}

TEST(MaskGrid, RoundTripsSpheresOffGrid) {
    expectRoundTrip(sphereMask({100, 90, 77}, {49.3, 40.1, 38.7}, 30.5), "sphere r 30.5");
    expectRoundTrip(sphereMask({131, 131, 131}, {65, 65, 65}, 64.9), "sphere touching the box");
    expectRoundTrip(sphereMask({50, 60, 70}, {0, 0, 0}, 45), "sphere cut by the corner");
}

TEST(MaskGrid, EmptyAndZeroSizedMasksGiveEmptyGrids) {
    for (const Dims& d : {Dims{0, 0, 0}, Dims{0, 5, 5}, Dims{33, 17, 9}}) {
        const Mask m(d);
        const auto grid = gridFromMask(m);
        EXPECT_TRUE(grid->empty()) << formatDims(d);
        EXPECT_EQ(grid->tree().leafCount(), 0u);
        expectRoundTrip(m, "empty " + formatDims(d));
    }
}

TEST(MaskGrid, FullMasksAreTilesOnly) {
    Mask full({256, 256, 128});
    for (int64_t i = 0; i < full.wordCount(); ++i) full.words()[i] = ~uint64_t(0);
    const auto grid = gridFromMask(full);
    // Four whole 128^3 nodes collapse to four tiles of the 4096^3 node; no leaf at all.
    EXPECT_EQ(grid->tree().leafCount(), 0u);
    EXPECT_EQ(grid->tree().activeTileCount(), 4u);
    expectRoundTrip(full, "full 256x256x128");

    // Not a multiple of 8 or 64: the border blocks stick out, so they are leaves.
    Mask odd({130, 129, 12});
    for (int64_t i = 0; i < odd.wordCount(); ++i) odd.words()[i] = ~uint64_t(0);
    odd.clearPadding();
    const auto oddGrid = gridFromMask(odd);
    // 16 x 16 x 1 interior blocks are full; the rest of the 17 x 17 x 2 blocks touch a border.
    EXPECT_EQ(oddGrid->tree().activeTileCount(), 16u * 16u * 1u);
    EXPECT_EQ(oddGrid->tree().leafCount(), 17u * 17u * 2u - 16u * 16u);
    expectRoundTrip(odd, "full 130x129x12");
}

TEST(MaskGrid, OneVoxelMasksAreOneLeaf) {
    const Dims d{70, 66, 131};
    for (const auto& p : {std::array<int64_t, 3>{0, 0, 0}, std::array<int64_t, 3>{69, 65, 130},
                          std::array<int64_t, 3>{64, 7, 8}, std::array<int64_t, 3>{63, 8, 127}}) {
        Mask m(d);
        m.set(p[0], p[1], p[2], true);
        const auto grid = gridFromMask(m);
        EXPECT_EQ(grid->tree().leafCount(), 1u);
        EXPECT_EQ(grid->activeVoxelCount(), 1u);
        EXPECT_TRUE(grid->tree().isValueOn(openvdb::Coord(int(p[0]), int(p[1]), int(p[2]))));
        expectRoundTrip(m, "one voxel");
    }
}

// A solid sphere is its surface leaves plus interior tiles. The exact counts come from the
// analytic sphere: a block is a tile when all 512 voxel centres are inside, a leaf when some are.
// By Cauchy's formula a surface of area A crosses about A * (3/2) / 8^2 blocks of side 8 (3/2 is
// the mean width of a unit cube), so the leaves grow with 4 pi r^2, not with the volume.
void expectSolidSphereIsMostlyTiles(int64_t n, double r, double maxLeafFractionOfBlocks) {
    const glm::dvec3 c(0.5 * double(n - 1) + 0.25, 0.5 * double(n - 1) - 0.125, 0.5 * double(n));
    const Mask m = sphereMask({n, n, n}, c, r);
    const auto grid = gridFromMask(m);

    uint64_t full = 0, mixed = 0;
    const int64_t b = (n + 7) / 8;
    for (int64_t kz = 0; kz < b; ++kz)
        for (int64_t ky = 0; ky < b; ++ky)
            for (int64_t kx = 0; kx < b; ++kx) {
                int inside = 0, total = 0;
                for (int64_t z = 8 * kz; z < 8 * kz + 8; ++z)
                    for (int64_t y = 8 * ky; y < 8 * ky + 8; ++y)
                        for (int64_t x = 8 * kx; x < 8 * kx + 8; ++x) {
                            ++total;
                            inside += x < n && y < n && z < n && insideSphere(c, r, x, y, z);
                        }
                full += inside == total;
                mixed += inside > 0 && inside < total;
            }
    const uint64_t leaves = grid->tree().leafCount();
    const uint64_t tileVoxels = grid->activeVoxelCount() - grid->tree().activeLeafVoxelCount();
    EXPECT_EQ(leaves, mixed);
    EXPECT_GT(grid->tree().activeTileCount(), 0u);
    EXPECT_EQ(tileVoxels, full * 512u);
    const double cauchy = 4.0 * std::numbers::pi * r * r * 1.5 / 64.0;
    EXPECT_LT(double(leaves), 1.1 * cauchy) << "r " << r;
    EXPECT_GT(double(leaves), 0.6 * cauchy) << "r " << r;
    // Blocks the volume would take as leaves if the grid were dense in leaves:
    const double volumeBlocks = double(m.count()) / 512.0;
    EXPECT_LT(double(leaves), maxLeafFractionOfBlocks * volumeBlocks) << "r " << r;
    EXPECT_GT(double(tileVoxels), 0.5 * double(m.count())) << "most voxels are in tiles, r " << r;
    expectRoundTrip(m, "solid sphere r " + std::to_string(r));
}

TEST(MaskGrid, SolidSphereOfRadius40IsMostlyTiles) {
    // At r = 40 the surface blocks still number 3/4 of the volume's 524 blocks.
    expectSolidSphereIsMostlyTiles(96, 40.0, 0.8);
}

TEST(MaskGrid, LargerSolidSphereLeavesGrowWithTheSurface) {
    expectSolidSphereIsMostlyTiles(256, 120.0, 0.3);
}

TEST(MaskGrid, FullNodesCollapseIntoCoarserTiles) {
    // A 128^3 node inside the sphere collapses into one tile of the 4096^3 node.
    const Mask m = sphereMask({384, 384, 384}, {191.5, 191.5, 191.5}, 180.0);
    const auto grid = gridFromMask(m);
    bool coarse = false;
    for (auto it = grid->tree().cbeginValueOn(); it; ++it)
        if (it.isTileValue() && it.getLevel() == 2) coarse = true;
    EXPECT_TRUE(coarse);
    expectRoundTrip(m, "sphere with a full 128^3 node");
}

/// The grid of `m` built from slabs of the given depths (cycled), written as a file: its bytes
/// must be gridFromMask's (the same tree, pruned to the same tiles).
void expectBuiltBySlabs(const Mask& m, const std::vector<int64_t>& depths, const std::string& what) {
    SCOPED_TRACE(what);
    MaskGridBuilder b(m.dims(), m.geometry());
    const int64_t sliceWords = m.wordsPerRow() * m.dim(1);
    size_t i = 0;
    for (int64_t z = 0; z < m.dim(2);) {
        const int64_t n = std::min(depths[i++ % depths.size()], m.dim(2) - z);
        Mask rows({m.dim(0), m.dim(1), n});
        std::copy(m.words() + z * sliceWords, m.words() + (z + n) * sliceWords, rows.words());
        b.add(rows, z, i % 2 == 0);
        z += n;
    }
    const auto built = b.finish();
    const auto whole = gridFromMask(m);
    EXPECT_EQ(built->tree().leafCount(), whole->tree().leafCount());
    EXPECT_EQ(built->tree().activeTileCount(), whole->tree().activeTileCount());
    test::TempDir dir;
    writeMaskGrid(*built, dir / "slabs.vdb", {{"k", "v"}});
    writeMaskGrid(*whole, dir / "whole.vdb", {{"k", "v"}});
    auto bytes = [](const fs::path& p) {
        std::ifstream f(p, std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(f), {});
    };
    EXPECT_EQ(bytes(dir / "slabs.vdb"), bytes(dir / "whole.vdb"));
}

TEST(MaskGrid, BuiltBySlabsIsTheWholeMasksGrid) {
    expectBuiltBySlabs(randomMask({63, 65, 37}, 0.4, 7), {1, 2, 7}, "random, thin slabs");
    expectBuiltBySlabs(sphereMask({384, 384, 384}, {191.5, 191.5, 191.5}, 180.0), {64}, "full nodes");
    expectBuiltBySlabs(sphereMask({100, 90, 77}, {49.3, 40.1, 38.7}, 30.5), {13, 3}, "sphere");
    expectBuiltBySlabs(Mask({33, 17, 9}), {4}, "empty");
    Mask full({256, 256, 128});
    for (int64_t i = 0; i < full.wordCount(); ++i) full.words()[i] = ~uint64_t(0);
    expectBuiltBySlabs(full, {5, 64}, "full");
}

TEST(MaskGrid, BuilderRefusesRowsOutOfOrderAndMissingRows) {
    MaskGridBuilder b({16, 8, 10}, Geometry{});
    EXPECT_THROW(b.add(Mask({16, 8, 3}), 1), UsageError);   // not where the rows end
    EXPECT_THROW(b.add(Mask({15, 8, 3}), 0), UsageError);   // another x
    b.add(Mask({16, 8, 6}), 0);
    EXPECT_THROW(b.add(Mask({16, 8, 6}), 6), UsageError);   // past the end
    EXPECT_THROW(b.finish(), UsageError);                   // rows 6 .. 9 never came
}

TEST(MaskGrid, TransformMapsIndexToTheGeometrysWorldPoint) {
    Geometry g;
    g.spacing = {0.33, 0.5, 1.7};
    g.origin = {1e6, -2.5e5, 3.25};
    g.direction =
        glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.3, glm::normalize(glm::dvec3(1, 2, 3))));
    g.registration = glm::translate(glm::dmat4(1.0), glm::dvec3(12.5, -3.0, 7.0)) *
                     glm::rotate(glm::dmat4(1.0), -0.2, glm::dvec3(0, 0, 1)) *
                     glm::scale(glm::dmat4(1.0), glm::dvec3(1.01, 0.99, 1.0));
    Mask m = sphereMask({40, 30, 20}, {20, 15, 10}, 9);
    m.geometry() = g;
    const auto grid = gridFromMask(m);
    const glm::dmat4 w = g.worldFromVoxel();
    for (const glm::dvec3 ijk : {glm::dvec3(0, 0, 0), glm::dvec3(39, 29, 19), glm::dvec3(7, 11, 13),
                                 glm::dvec3(-3, 100, 2.5)}) {
        const glm::dvec4 expected = w * glm::dvec4(ijk, 1.0);
        const openvdb::Vec3d got =
            grid->transform().indexToWorld(openvdb::Vec3d(ijk.x, ijk.y, ijk.z));
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(got[a], expected[a], kWorldToleranceMm);
        const openvdb::Vec3d back = grid->transform().worldToIndex(got);
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(back[a], ijk[a], 1e-9);
    }
    EXPECT_THROW(
        {
            Geometry p;
            p.registration[0][3] = 0.5;  // projective: not an affine map
            transformFromGeometry(p);
        },
        InputError);
}

TEST(MaskGrid, GridsWithVoxelsOutsideDimsAreInputErrors) {
    const Dims d{20, 10, 9};
    for (const openvdb::Coord& c :
         {openvdb::Coord(-1, 0, 0), openvdb::Coord(20, 0, 0), openvdb::Coord(0, 10, 0),
          openvdb::Coord(0, 0, 9), openvdb::Coord(5, 5, -8)}) {
        auto grid = openvdb::MaskGrid::create();
        grid->tree().setValueOn(openvdb::Coord(1, 1, 1));
        grid->tree().setValueOn(c);
        EXPECT_THROW(maskFromGrid(*grid, d, {}), InputError) << c;
    }
    // A tile that reaches past the dims.
    auto tiled = openvdb::MaskGrid::create();
    tiled->tree().addTile(1, openvdb::Coord(16, 0, 0), true, true);
    EXPECT_THROW(maskFromGrid(*tiled, d, {}), InputError);
    EXPECT_NO_THROW(maskFromGrid(*tiled, {24, 8, 8}, {}));
    EXPECT_EQ(maskFromGrid(*tiled, {24, 8, 8}, {}).count(), 512);
}

TEST_F(MaskGridFiles, SameBytesForAnyThreadCountAndEveryWrite) {
    Mask m = randomMask({90, 70, 50}, 0.1, 5);
    Mask s = sphereMask({150, 140, 130}, {70.5, 69, 66}, 55);
    s.geometry().spacing = {0.33, 0.33, 1.0};
    // Every block a leaf: a 2.3 MB stream, so zstd runs over several 1 MiB frames.
    Mask big = randomMask({256, 256, 128}, 0.3, 6);
    for (const Mask* mask : {&m, &s, &big}) {
        std::vector<std::string> files;
        const std::map<std::string, std::string> meta{{"entry", "liver"}, {"version", "3"}};
        auto write = [&](bool threaded) {
            const fs::path p = mDir / ("m" + std::to_string(files.size()) + ".vdb.zst");
            writeMaskGrid(*gridFromMask(*mask, threaded), p, meta);
            files.push_back(readFile(p));
        };
        write(false);
        {
            ThreadLimit one(1);
            write(true);
        }
        {
            ThreadLimit two(2);
            write(true);
            write(true);
        }
        for (const std::string& f : files) EXPECT_EQ(f, files.front());
        // Read and write again: still the same bytes.
        const fs::path again = mDir / "again.vdb.zst";
        writeMaskGrid(*readMaskGrid(mDir / "m0.vdb.zst"), again, meta);
        EXPECT_EQ(readFile(again), files.front());
    }
}

TEST_F(MaskGridFiles, WriteReadRoundTripKeepsBitsTransformAndMetadata) {
    Mask m = sphereMask({77, 65, 33}, {40, 30, 16}, 20);
    m.geometry().spacing = {0.33, 0.33, 1.0};
    m.geometry().origin = {1e6, 1e6, -1e6};
    const fs::path p = mDir / "entry.vdb.zst";
    const std::map<std::string, std::string> meta{{"cryoatlas:entry", "kidney_left"},
                                                  {"cryoatlas:mask_hash", hashMask(m)}};
    const auto grid = gridFromMask(m);
    writeMaskGrid(*grid, p, meta);
    std::map<std::string, std::string> gotMeta{{"stale", "x"}};
    const auto back = readMaskGrid(p, &gotMeta);
    EXPECT_EQ(gotMeta, meta);
    EXPECT_EQ(back->getName(), "mask");
    EXPECT_EQ(back->getGridClass(), openvdb::GRID_UNKNOWN);
    EXPECT_EQ(back->transform(), grid->transform());
    EXPECT_TRUE(maskFromGrid(*back, m.dims(), m.geometry()).sameBits(m));
    EXPECT_EQ(back->tree().leafCount(), grid->tree().leafCount());
    EXPECT_EQ(back->tree().activeTileCount(), grid->tree().activeTileCount());
}

TEST_F(MaskGridFiles, BadFilesAreClearErrorsNamingTheFile) {
    const fs::path good = mDir / "good.vdb.zst";
    writeMaskGrid(*gridFromMask(sphereMask({64, 64, 64}, {31, 33, 30}, 25)), good, {});
    const std::string bytes = readFile(good);
    ASSERT_GT(bytes.size(), 100u);
    auto expectError = [&](const fs::path& p, bool io) {
        try {
            readMaskGrid(p);
            ADD_FAILURE() << p << " was accepted";
        } catch (const IoError& e) {
            EXPECT_TRUE(io) << e.what();
            EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
        } catch (const InputError& e) {
            EXPECT_FALSE(io) << e.what();
            EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
        }
    };
    expectError(mDir / "missing.vdb.zst", true);
    expectError(mDir, true);  // a directory

    const fs::path bad = mDir / "bad.vdb.zst";
    for (size_t keep :
         {size_t(0), size_t(1), size_t(10), bytes.size() / 2, bytes.size() - 8, bytes.size() - 1}) {
        writeFile(bad, bytes.substr(0, keep));
        expectError(bad, false);
    }
    for (size_t at :
         {size_t(12), bytes.size() / 3, bytes.size() / 2, bytes.size() - 6, bytes.size() - 2}) {
        std::string corrupt = bytes;
        corrupt[at] = char(corrupt[at] ^ 0x5a);
        writeFile(bad, corrupt);
        expectError(bad, false);
    }
    writeFile(bad, bytes + "trailing");
    expectError(bad, false);
    writeFile(bad, std::string(4096, 'x'));
    expectError(bad, false);

    // Every single-byte change anywhere in a blob (index, frame headers, blocks, checksums) is
    // caught before OpenVDB parses the stream, even where zstd's decoder would give back the
    // same content (a changed but unused Huffman weight, say): the index has each frame's CRC.
    writeMaskGrid(*gridFromMask(oldBlobMask()), good, {});
    const std::string small = readFile(good);
    // Every byte of the index and the frame header, then every third (the reads go through
    // files, which is slow on a loaded disk).
    for (size_t at = 0; at < small.size(); at += at < 96 ? 1 : 3) {
        std::string corrupt = small;
        corrupt[at] = char(corrupt[at] ^ (at % 2 ? 0x01 : 0x80));
        writeFile(bad, corrupt);
        expectError(bad, false);
    }
}

TEST_F(MaskGridFiles, BlobsCutAtAFrameBoundaryAreRefused) {
    // Every block a leaf: a 2.3 MB stream, three zstd frames, each of which is valid alone.
    const fs::path good = mDir / "big.vdb.zst", bad = mDir / "bad.vdb.zst";
    writeMaskGrid(*gridFromMask(randomMask({256, 256, 128}, 0.3, 6)), good, {});
    const std::string bytes = readFile(good);
    const std::vector<size_t> ends = frameEnds(bytes);
    ASSERT_EQ(ends.size(), 3u);
    ASSERT_EQ(ends.back(), bytes.size());
    for (size_t keep : {ends[0], ends[1], ends[1] + 1}) {
        writeFile(bad, bytes.substr(0, keep));
        EXPECT_THROW(readMaskGrid(bad), InputError) << keep;
    }
    // A frame repeated, or two frames swapped, with the index unchanged.
    const size_t start = 8 + u32At(bytes, 4);
    const std::string f0 = bytes.substr(start, ends[0] - start);
    const std::string f1 = bytes.substr(ends[0], ends[1] - ends[0]);
    writeFile(bad, bytes + f1);
    EXPECT_THROW(readMaskGrid(bad), InputError);
    const std::string swapped = bytes.substr(0, start) + f1 + f0 + bytes.substr(ends[1]);
    ASSERT_EQ(swapped.size(), bytes.size());
    writeFile(bad, swapped);
    EXPECT_THROW(readMaskGrid(bad), InputError);
}

TEST_F(MaskGridFiles, OldGzipBlobsStayReadable) {
    // Written by the old writer, byte for byte.
    const fs::path old = mDir / "old.vdb.gz";
    const std::string oldBytes = fromHex(kOldGzipBlobHex);
    ASSERT_EQ(uint8_t(oldBytes[0]), 0x1f);
    writeFile(old, oldBytes);
    const Mask expected = oldBlobMask();
    std::map<std::string, std::string> meta;
    const auto grid = readMaskGrid(old, &meta);
    EXPECT_EQ(meta, (std::map<std::string, std::string>{{"cryoatlas:entry", "old_blob"}}));
    EXPECT_TRUE(maskFromGrid(*grid, expected.dims(), expected.geometry()).sameBits(expected));
    EXPECT_EQ(grid->transform(), *transformFromGeometry(expected.geometry()));
    // Its content is a bare stream with a content UUID, which is read too.
    const fs::path bare = mDir / "old.vdb";
    writeFile(bare, gunzipBytes(oldBytes));
    EXPECT_TRUE(maskFromGrid(*readMaskGrid(bare), expected.dims(), {}).sameBits(expected));
    // Rewritten, it is the new form, and the same grid.
    const fs::path now = mDir / "now.vdb.zst";
    writeMaskGrid(*grid, now, meta);
    EXPECT_TRUE(isChunkedZstd(readFile(now)));
    EXPECT_TRUE(maskFromGrid(*readMaskGrid(now), expected.dims(), {}).sameBits(expected));
    // Its corruption is still caught, by the gzip CRC-32.
    std::string corrupt = oldBytes;
    corrupt[oldBytes.size() / 2] = char(corrupt[oldBytes.size() / 2] ^ 0x10);
    writeFile(old, corrupt);
    EXPECT_THROW(readMaskGrid(old), InputError);
    writeFile(old, oldBytes.substr(0, oldBytes.size() - 4));
    EXPECT_THROW(readMaskGrid(old), InputError);

    // A multi-megabyte stream gzipped whole (as `gzip -9` would) is read too.
    const Mask big = randomMask({256, 256, 128}, 0.3, 6);
    writeMaskGrid(*gridFromMask(big), now, {});
    writeFile(old, gzipBytes(zstdDecompressBytes(readFile(now)), 9));
    EXPECT_TRUE(maskFromGrid(*readMaskGrid(old), big.dims(), {}).sameBits(big));
}

TEST_F(MaskGridFiles, TheThreeFormsAreToldApartByTheirMagic) {
    const Mask m = sphereMask({70, 60, 50}, {35, 30, 25}, 20);
    const fs::path blob = mDir / "m.vdb.zst", gz = mDir / "m.vdb.gz", bare = mDir / "m.vdb";
    writeMaskGrid(*gridFromMask(m), blob, {{"k", "v"}});
    const std::string bytes = readFile(blob);
    // The index: a zstd skippable frame (magic 0x184D2A5C) holding the tag "CRYOZSTD".
    EXPECT_EQ(u32At(bytes, 0), 0x184D2A5Cu);
    EXPECT_EQ(bytes.substr(8, 8), "CRYOZSTD");
    EXPECT_EQ(u32At(bytes, 8 + u32At(bytes, 4)), uint32_t(ZSTD_MAGICNUMBER));
    const std::string stream = zstdDecompressBytes(bytes);
    writeFile(bare, stream);
    writeFile(gz, gzipBytes(stream, 6));
    for (const fs::path& p : {blob, gz, bare}) {
        std::map<std::string, std::string> meta;
        EXPECT_TRUE(maskFromGrid(*readMaskGrid(p, &meta), m.dims(), {}).sameBits(m)) << p;
        EXPECT_EQ(meta.at("k"), "v") << p;
    }
    // A zstd stream that is not ours (no index) is refused, naming the file.
    std::string plain(ZSTD_compressBound(stream.size()), '\0');
    plain.resize(ZSTD_compress(plain.data(), plain.size(), stream.data(), stream.size(), 3));
    writeFile(bare, plain);
    try {
        readMaskGrid(bare);
        ADD_FAILURE() << "a plain zstd stream was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(bare.string()), std::string::npos) << e.what();
    }
}

TEST(ChunkedZstd, RoundTripsAnySizeWithBytesIndependentOfThreads) {
    std::mt19937_64 rng(11);
    for (size_t size : {size_t(0), size_t(1), size_t(1023), size_t(1024), size_t(1025),
                        size_t(5000), size_t(64 * 1024 + 7)}) {
        std::string content(size, '\0');
        for (char& c : content) c = char(rng() % 7);  // compressible, not trivially
        const std::string serial = compressChunkedZstd(content, 9, 1024, "t", false);
        {
            ThreadLimit two(2);
            EXPECT_EQ(compressChunkedZstd(content, 9, 1024, "t", true), serial) << size;
        }
        EXPECT_TRUE(isChunkedZstd(serial));
        EXPECT_EQ(u32At(serial, 8 + 24), (size + 1023) / 1024) << "frames";
        EXPECT_EQ(decompressChunkedZstd(serial, "t", false), content) << size;
        EXPECT_EQ(decompressChunkedZstd(serial, "t", true), content) << size;
        EXPECT_EQ(zstdDecompressBytes(serial), content) << size;
    }
    EXPECT_THROW(compressChunkedZstd("x", 0, 1024, "t"), UsageError);
    EXPECT_THROW(compressChunkedZstd("x", ZSTD_maxCLevel() + 1, 1024, "t"), UsageError);
    EXPECT_THROW(compressChunkedZstd("x", 3, 1000, "t"), UsageError);
    EXPECT_THROW(decompressChunkedZstd("not a container", "t"), InputError);
}

TEST_F(MaskGridFiles, BareVdbStreamsAreReadAndCheckedByTheirUuid) {
    const Mask m = sphereMask({40, 40, 40}, {20, 20, 20}, 12);
    const auto grid = gridFromMask(m);
    const fs::path blob = mDir / "entry.vdb.zst", bare = mDir / "entry.vdb";
    writeMaskGrid(*grid, blob, {{"k", "v"}});
    const std::string stream = zstdDecompressBytes(readFile(blob));
    ASSERT_GT(stream.size(), 64u);
    writeFile(bare, stream);
    std::map<std::string, std::string> meta;
    EXPECT_TRUE(maskFromGrid(*readMaskGrid(bare, &meta), m.dims(), {}).sameBits(m));
    EXPECT_EQ(meta.at("k"), "v");
    // The same stream through OpenVDB's own reader (what vdb_print uses).
    openvdb::io::File file(bare.string());
    file.open(false);
    const auto grids = file.getGrids();
    file.close();
    ASSERT_EQ(grids->size(), 1u);
    EXPECT_EQ(grids->front()->activeVoxelCount(), grid->activeVoxelCount());

    for (size_t at : {stream.size() / 2, stream.size() - 3}) {
        std::string corrupt = stream;
        corrupt[at] = char(corrupt[at] ^ 1);
        writeFile(bare, corrupt);
        EXPECT_THROW(readMaskGrid(bare), InputError);
    }
    writeFile(bare, stream.substr(0, stream.size() - 100));
    EXPECT_THROW(readMaskGrid(bare), InputError);
    // OpenVDB's own writer stamps a random UUID, which the content check refuses.
    openvdb::io::File(bare.string()).write({grid});
    EXPECT_THROW(readMaskGrid(bare), InputError);
}

}  // namespace
}  // namespace cryoatlas
