// Reading by slabs: every reader (slice stacks of each pixel type, Visible Human .raw slices,
// NRRD raw attached and detached, big-endian and converted types, NIfTI, MetaImage, and gzip and
// zlib data inflated as the slabs are read, truncated or too long streams refused) gives, slab after slab, exactly what the whole-volume read gives, for slabs of
// 1, 2 and 7 slices (thinner than, and not dividing, the volume); NaN is reported at its z in the
// whole volume; and the streaming NRRD writer writes writeNrrd's bytes and hashes them as
// hashFile and hashVolume do.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "ingest/metaimage.h"
#include "ingest/nifti.h"
#include "ingest/nrrd.h"
#include "ingest/raw_nrrd_writer.h"
#include "ingest/slice_stack.h"
#include "ingest/vh_raw.h"
#include "ingest/volume_file.h"
#include "reader_test_support.h"
#include "support/test_support.h"

namespace cryoatlas::ingest {
namespace {

using test::TempDir;
using test::writeFile;

template <typename T>
Volume<T> pattern(const Dims& d, int salt) {
    Volume<T> v(d);
    for (int64_t i = 0; i < v.size(); ++i) {
        const auto k = uint32_t(i * 2654435761u + uint32_t(salt) * 40503u);
        if constexpr (std::is_same_v<T, Rgb8>)
            v.data()[i] = Rgb8{uint8_t(k >> 8), uint8_t(k >> 16), uint8_t(k >> 24)};
        else if constexpr (std::is_same_v<T, float>)
            v.data()[i] = float(int(k % 20001) - 10000) / 8.0f;
        else
            v.data()[i] = T(k >> 7);
    }
    return v;
}

// Reads the whole volume slab by slab and stitches the slabs together.
AnyVolume readBySlabs(SlabReader& reader, int64_t slab) {
    const Dims d = reader.dims();
    AnyVolume whole = makeVolume(reader.type(), d, reader.geometry());
    const size_t sliceBytes = size_t(d[0] * d[1]) * voxelBytes(reader.type());
    int64_t advanced = 0;
    struct Count : Progress {
        int64_t* n;
        explicit Count(int64_t* c) : n(c) {}
        void onAdvance(int64_t done) override { *n = done; }
    } progress(&advanced);
    progress.begin("test", d[2], "slices");
    for (int64_t z = 0; z < d[2]; z += slab) {
        AnyVolume part = makeVolume(reader.type(), {d[0], d[1], std::min(slab, d[2] - z)});
        reader.read(z, part, progress, true);
        std::memcpy(bytesOf(whole) + size_t(z) * sliceBytes, bytesOf(part), byteCount(part));
    }
    EXPECT_EQ(advanced, d[2]);
    return whole;
}

void expectSlabsEqualWhole(SlabReader& reader, const AnyVolume& whole) {
    for (int64_t slab : {1, 2, 7}) {
        SCOPED_TRACE("slab of " + std::to_string(slab));
        const AnyVolume v = readBySlabs(reader, slab);
        EXPECT_EQ(voxelTypeOf(v), voxelTypeOf(whole));
        EXPECT_EQ(dimsOf(v), dimsOf(whole));
        EXPECT_TRUE(geometryOf(v) == geometryOf(whole));
        EXPECT_EQ(hashVolume(v), hashVolume(whole));
    }
}

TEST(SlabReader, SliceStacksOfEveryPixelTypeReadBySlabsAsWhole) {
    TempDir dir;
    const Dims d{9, 5, 11};
    const std::vector<AnyVolume> volumes = {AnyVolume(pattern<uint8_t>(d, 1)),
                                            AnyVolume(pattern<uint16_t>(d, 2)),
                                            AnyVolume(pattern<Rgb8>(d, 3))};
    for (size_t i = 0; i < volumes.size(); ++i) {
        const auto sub = dir / std::to_string(i);
        writeSliceStack(volumes[i], sub);
        const auto files = listSliceFiles({sub.string()});
        auto reader = openSliceStack(files);
        EXPECT_EQ(reader->type(), voxelTypeOf(volumes[i]));
        EXPECT_EQ(hashVolume(readSliceStack(files)), hashVolume(volumes[i]));
        expectSlabsEqualWhole(*reader, volumes[i]);
    }
}

TEST(SlabReader, AMismatchedSliceFailsWhenItsSlabIsReadNamingTheFile) {
    TempDir dir;
    writeSliceStack(AnyVolume(pattern<uint8_t>({6, 4, 5}, 1)), dir / "s");
    writeSliceStack(AnyVolume(pattern<uint8_t>({7, 4, 1}, 1)), dir / "t");
    std::filesystem::copy_file(dir / "t" / "0000.png", dir / "s" / "0003.png",
                               std::filesystem::copy_options::overwrite_existing);
    auto reader = openSliceStack(listSliceFiles({(dir / "s").string()}));
    AnyVolume slab = makeVolume(VoxelType::UInt8, {6, 4, 2});
    reader->read(0, slab, Progress::none(), true);  // slices 0 and 1 are fine
    try {
        reader->read(2, slab, Progress::none(), true);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("0003.png"), std::string::npos) << e.what();
    }
    AnyVolume wrong = makeVolume(VoxelType::UInt8, {6, 4, 3});
    EXPECT_THROW(reader->read(3, wrong, Progress::none(), true), UsageError);  // past the end
}

TEST(SlabReader, VisibleHumanRawSlicesBySlabsReportTheMissingOnes) {
    TempDir dir;
    const VhRawLayout layout{6, 4};
    std::vector<std::filesystem::path> files;
    Volume<Rgb8> expected({6, 4, 9});
    for (int z = 0; z < 9; ++z) {
        std::string planar(3 * 24, '\0');
        if (z != 4 && z != 8)
            for (int i = 0; i < 24; ++i) {
                planar[size_t(i)] = char(i + z);
                planar[size_t(24 + i)] = char(100 + i);
                planar[size_t(48 + i)] = char(200 + z);
                expected.slice(z)[i] = Rgb8{uint8_t(i + z), uint8_t(100 + i), uint8_t(200 + z)};
            }
        files.push_back(dir / (std::to_string(z) + ".raw"));
        writeFile(files.back(), planar);
    }
    VhRawReader reader(files, layout);
    expectSlabsEqualWhole(reader, AnyVolume(expected));
    EXPECT_EQ(reader.missingSlices(), (std::vector<int64_t>{4, 8}));
    writeFile(files[3], "short");
    EXPECT_THROW(VhRawReader(files, layout), InputError);  // sizes are checked on opening
}

TEST(SlabReader, VolumeFilesBySlabsAsWholeReads) {
    TempDir dir;
    Volume<uint16_t> u16 = pattern<uint16_t>({5, 3, 10}, 4);
    u16.geometry().spacing = {0.5, 0.75, 2.0};
    u16.geometry().origin = {-3, 4, 10};
    Volume<float> f32 = pattern<float>({4, 3, 8}, 5);
    Volume<Rgb8> rgb = pattern<Rgb8>({3, 2, 9}, 6);
    writeNrrd(AnyVolume(u16), dir / "u16.nrrd", NrrdEncoding::Raw);
    writeNrrd(AnyVolume(f32), dir / "f32.nrrd", NrrdEncoding::Raw);
    writeNrrd(AnyVolume(rgb), dir / "rgb.nrrd", NrrdEncoding::Gzip);  // decoded whole on opening
    // Hand-written: big-endian shorts (converted to float) in a detached file with a byte skip,
    // a NIfTI with a scale, and a MetaImage with its data in a .raw file.
    const std::vector<int16_t> s16 = ramp<int16_t>(4 * 2 * 9, -300, 7);
    writeFile(dir / "s16.raw", "skipme" + pack(s16, true));
    writeFile(dir / "s16.nhdr",
              "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 2 9\nendian: big\nencoding: raw\n"
              "byte skip: 6\ndata file: s16.raw\n\n");
    writeFile(dir / "m.raw", pack(ramp<uint8_t>(3 * 3 * 7, 0, 1), false));
    writeFile(dir / "m.mhd",
              "ObjectType = Image\nNDims = 3\nDimSize = 3 3 7\nElementType = MET_UCHAR\n"
              "ElementSpacing = 1 2 3\nElementDataFile = m.raw\n");
    // Compressed, inflated as the slabs are read: a .nii.gz with a scale, a MetaImage with LOCAL
    // zlib data, and a gzip NRRD of two concatenated members (as `cat a.gz b.gz` makes).
    NiftiSpec nii;
    nii.dim = {3, 5, 4, 9, 1, 1, 1, 1};
    nii.datatype = 4;  // int16
    nii.slope = 0.5f;
    nii.inter = -3.0f;
    const std::vector<int16_t> n16 = ramp<int16_t>(5 * 4 * 9, -90, 3);
    writeFile(dir / "n.nii.gz", gzip(niftiHeader(nii) + pack(n16, false)));
    const std::string m8 = pack(ramp<uint8_t>(4 * 3 * 10, 7, 1), false);
    writeFile(dir / "z.mha",
              "ObjectType = Image\nNDims = 3\nDimSize = 4 3 10\nElementType = MET_UCHAR\n"
              "CompressedData = True\nElementDataFile = LOCAL\n" + gzip(m8));
    const std::string u16half = pack(ramp<uint16_t>(3 * 2 * 11, 100, 9), false);
    writeFile(dir / "two.nrrd",
              "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 3 2 11\nendian: little\n"
              "encoding: gzip\n\n" + gzip(u16half.substr(0, 50)) + gzip(u16half.substr(50)));
    for (const char* name : {"u16.nrrd", "f32.nrrd", "rgb.nrrd", "s16.nhdr", "m.mhd", "n.nii.gz",
                             "z.mha", "two.nrrd"}) {
        SCOPED_TRACE(name);
        auto reader = openVolumeFile(dir / name);
        expectSlabsEqualWhole(*reader, readVolumeFile(dir / name));
    }
    EXPECT_EQ(voxelTypeOf(readVolumeFile(dir / "s16.nhdr")), VoxelType::Float32);

    // A compressed stream that ends early, or runs on past the voxels, fails the slab that meets
    // it, naming the file; reading a slab again starts the stream over.
    const std::string full = gzip(u16half);
    writeFile(dir / "cut.nrrd",
              "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 3 2 11\nendian: little\n"
              "encoding: gzip\n\n" + full.substr(0, full.size() - 12));
    writeFile(dir / "long.nrrd",
              "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 3 2 10\nendian: little\n"
              "encoding: gzip\n\n" + full);
    for (const char* name : {"cut.nrrd", "long.nrrd"}) {
        SCOPED_TRACE(name);
        auto reader = openVolumeFile(dir / name);
        AnyVolume slab = makeVolume(reader->type(), {3, 2, 5});
        reader->read(0, slab, Progress::none(), true);
        reader->read(0, slab, Progress::none(), true);  // again, from the start
        AnyVolume rest = makeVolume(reader->type(), {3, 2, reader->dims()[2] - 5});
        try {
            reader->read(5, rest, Progress::none(), true);
            ADD_FAILURE() << "no error";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
        }
        EXPECT_THROW(readVolumeFile(dir / name), InputError);  // as the whole read
    }
}

TEST(SlabReader, NotANumberIsReportedAtItsSliceInTheWholeVolume) {
    TempDir dir;
    std::vector<float> values(3 * 2 * 6, 1.0f);
    values[3 * 2 * 4 + 1] = std::numeric_limits<float>::quiet_NaN();  // voxel 1,0,4
    writeFile(dir / "n.nrrd",
              "NRRD0004\ntype: float\ndimension: 3\nsizes: 3 2 6\nendian: little\n"
              "encoding: raw\n\n" + pack(values, false));
    auto reader = openNrrd(dir / "n.nrrd");  // opening reads no voxels
    AnyVolume slab = makeVolume(VoxelType::Float32, {3, 2, 2});
    reader->read(0, slab, Progress::none(), true);
    try {
        reader->read(4, slab, Progress::none(), true);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("voxel 1,0,4"), std::string::npos) << e.what();
    }
    writeFile(dir / "short.nrrd",
              "NRRD0004\ntype: float\ndimension: 3\nsizes: 3 2 6\nendian: little\n"
              "encoding: raw\n\n" + pack(std::vector<float>(5, 0.0f), false));
    EXPECT_THROW(openNrrd(dir / "short.nrrd"), InputError);  // sizes are checked on opening
}

TEST(RawNrrdWriter, WritesWriteNrrdsBytesAndHashesThemAsTheyPass) {
    TempDir dir;
    Volume<uint16_t> v = pattern<uint16_t>({7, 3, 10}, 9);
    writeNrrd(AnyVolume(v), dir / "whole.nrrd", NrrdEncoding::Raw);
    RawNrrdWriter w(dir / "slabs.nrrd", VoxelType::UInt16, v.dims());
    for (int64_t z = 0; z < 10; z += 3) {
        const AnyVolume slab = cropVolume(AnyVolume(v), {0, 0, z}, {7, 3, z + 3});
        w.append(slab);
    }
    EXPECT_THROW(w.append(AnyVolume(Volume<uint16_t>({7, 3, 1}))), UsageError);  // past the end
    const auto h = w.finish();
    EXPECT_EQ(test::readFile(dir / "slabs.nrrd"), test::readFile(dir / "whole.nrrd"));
    EXPECT_EQ(h.file, hashFile(dir / "whole.nrrd"));
    EXPECT_EQ(h.content, hashVolume(AnyVolume(v)));
    EXPECT_EQ(hashVolume(readNrrd(dir / "slabs.nrrd")), h.content);

    RawNrrdWriter unfinished(dir / "u.nrrd", VoxelType::UInt8, {2, 2, 3});
    unfinished.append(AnyVolume(Volume<uint8_t>({2, 2, 2})));
    EXPECT_THROW(unfinished.append(AnyVolume(Volume<uint16_t>({2, 2, 1}))), UsageError);
    EXPECT_THROW(unfinished.finish(), UsageError);
}

}  // namespace
}  // namespace cryoatlas::ingest
