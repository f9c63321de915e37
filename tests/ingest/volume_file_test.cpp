// Volume file dispatch: the extension (without case, with .nii.gz) picks the reader.
#include <gtest/gtest.h>

#include "atlas/core/error.h"
#include "ingest/nrrd.h"
#include "ingest/volume_file.h"
#include "support/test_support.h"

namespace cryoatlas::ingest {
namespace {

using test::TempDir;
using test::writeFile;

TEST(VolumeFile, RecognisesExtensionsWithoutCase) {
    for (const char* name :
         {"a.nrrd", "a.NRRD", "b.nhdr", "c.mhd", "c.MHA", "d.nii", "d.nii.gz", "dir.x/d.NII.GZ"})
        EXPECT_TRUE(isVolumeFile(name)) << name;
    for (const char* name :
         {"a.png", "a.gz", "a.raw", "a.zraw", "nrrd", ".nii", "a.nii.gz.bak", "a.nrrd/", ""})
        EXPECT_FALSE(isVolumeFile(name)) << name;
}

TEST(VolumeFile, DispatchesToTheMatchingReader) {
    TempDir dir;
    Volume<uint16_t> v({3, 2, 2}, 7);
    writeNrrd(v, dir / "a.NRRD");
    EXPECT_EQ(std::get<Volume<uint16_t>>(readVolumeFile(dir / "a.NRRD")), v);

    writeFile(dir / "b.MHA",
              "NDims = 3\nDimSize = 2 2 1\nElementType = MET_UCHAR\n"
              "ElementDataFile = LOCAL\n\x01\x02\x03\x04");
    const AnyVolume b = readVolumeFile(dir / "b.MHA");
    EXPECT_EQ(std::get<Volume<uint8_t>>(b)(1, 1, 0), 4);

    // Garbage under a NIfTI name reaches the NIfTI reader, which says what is wrong.
    writeFile(dir / "c.nii.gz", std::string(400, 'x'));
    try {
        readVolumeFile(dir / "c.nii.gz");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("NIfTI"), std::string::npos) << e.what();
    }
}

TEST(VolumeFile, RefusesUnknownExtensionsNamingTheValidOnes) {
    TempDir dir;
    writeFile(dir / "a.png", "x");
    try {
        readVolumeFile(dir / "a.png");
        FAIL();
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("a.png"), std::string::npos) << m;
        EXPECT_NE(m.find(".nii.gz"), std::string::npos) << m;
        EXPECT_NE(m.find(".mhd"), std::string::npos) << m;
    }
}

}  // namespace
}  // namespace cryoatlas::ingest
