// Visible Human planar raw slices: interleaving, missing (all-zero) slices, progress, threading
// independence, and files of the wrong size.
#include <gtest/gtest.h>

#include "atlas/core/error.h"
#include "ingest/vh_raw.h"
#include "support/test_support.h"

namespace cryoatlas::ingest {
namespace {

using test::TempDir;
using test::writeFile;

constexpr VhRawLayout kLayout{5, 3};

// A planar slice whose pixel i is (r, g, b) = (i + z, 100 + i, 200 + z).
std::string planarSlice(int z) {
    const int n = int(kLayout.width * kLayout.height);
    std::string s(size_t(3 * n), '\0');
    for (int i = 0; i < n; ++i) {
        s[size_t(i)] = char(i + z);
        s[size_t(n + i)] = char(100 + i);
        s[size_t(2 * n + i)] = char(200 + z);
    }
    return s;
}

class CountingProgress : public Progress {
public:
    void begin(const std::string& label, int64_t total, const std::string& unit) override {
        Progress::begin(label, total, unit);
        ++mBegun;
    }
    void end() override { ++mEnded; }
    int mBegun = 0, mEnded = 0;
};

TEST(VhRaw, InterleavesPlanarSlicesAndReportsMissingOnes) {
    TempDir dir;
    std::vector<std::filesystem::path> files;
    for (int z = 0; z < 4; ++z) {
        files.push_back(dir / (std::to_string(z) + ".raw"));
        writeFile(files.back(), z == 2 ? std::string(size_t(3 * 5 * 3), '\0') : planarSlice(z));
    }
    CountingProgress progress;
    const VhRawResult r = readVhRawSlices(files, kLayout, progress);
    EXPECT_EQ(r.volume.dims(), (Dims{5, 3, 4}));
    EXPECT_EQ(r.missingSlices, (std::vector<int64_t>{2}));
    EXPECT_EQ(r.volume(1, 0, 0), (Rgb8{1, 101, 200}));
    EXPECT_EQ(r.volume(4, 2, 3), (Rgb8{uint8_t(14 + 3), uint8_t(114), uint8_t(203)}));
    EXPECT_EQ(r.volume(3, 1, 2), (Rgb8{0, 0, 0}));
    EXPECT_EQ(progress.mBegun, 1);
    EXPECT_EQ(progress.mEnded, 1);
    EXPECT_EQ(progress.done(), 4);
    EXPECT_EQ(progress.total(), 4);

    const VhRawResult serial = readVhRawSlices(files, kLayout, Progress::none(), false);
    EXPECT_EQ(serial.volume, r.volume);
    EXPECT_EQ(serial.missingSlices, r.missingSlices);
}

TEST(VhRaw, RefusesFilesOfTheWrongSize) {
    TempDir dir;
    const auto good = dir / "good.raw", bad = dir / "bad.raw";
    writeFile(good, planarSlice(0));
    writeFile(bad, planarSlice(0).substr(1));
    try {
        readVhRawSlices({good, bad}, kLayout);
        FAIL();
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("bad.raw"), std::string::npos) << m;
        EXPECT_NE(m.find("45"), std::string::npos) << m;
        EXPECT_NE(m.find("44"), std::string::npos) << m;
    }
    writeFile(bad, planarSlice(0) + "x");
    EXPECT_THROW(readVhRawSlices({good, bad}, kLayout), InputError);
    // The default layout is the Visible Human's 2048 x 1216.
    EXPECT_THROW(readVhRawSlices({good}), InputError);
    EXPECT_THROW(readVhRawSlices({}, kLayout), InputError);
    EXPECT_THROW(readVhRawSlices({dir / "missing.raw"}, kLayout), NotFoundError);
    EXPECT_THROW(readVhRawSlices({good}, VhRawLayout{0, 3}), UsageError);
}

}  // namespace
}  // namespace cryoatlas::ingest
