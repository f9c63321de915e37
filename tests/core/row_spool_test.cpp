// RowSpool: what is appended reads back by ranges, in memory and in an unlinked file that leaves
// nothing in its directory; reads past the end and directories that cannot hold a file are errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <numeric>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/row_spool.h"
#include "support/test_support.h"

namespace cryoatlas {
namespace {

namespace fs = std::filesystem;

void expectReadsBack(RowSpool& spool) {
    std::vector<uint64_t> words(10000);
    std::iota(words.begin(), words.end(), uint64_t(1) << 40);
    for (size_t part = 0; part < 4; ++part)
        spool.append(words.data() + part * 2500, 2500 * sizeof(uint64_t));
    EXPECT_EQ(spool.size(), words.size() * sizeof(uint64_t));
    std::vector<uint64_t> back(3001);
    spool.read(1234 * sizeof(uint64_t), back.data(), back.size() * sizeof(uint64_t));
    EXPECT_TRUE(std::equal(back.begin(), back.end(), words.begin() + 1234));
    EXPECT_THROW(spool.read(9999 * sizeof(uint64_t), back.data(), 16), UsageError);
}

TEST(RowSpool, ReadsBackWhatWasAppendedInMemoryAndInAFile) {
    RowSpool memory;
    expectReadsBack(memory);
    test::TempDir dir;
    {
        RowSpool file(dir.path());
        expectReadsBack(file);
        EXPECT_TRUE(fs::is_empty(dir.path())) << "the scratch file has no name";
    }
    EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(RowSpool, ADirectoryThatCannotHoldAFileIsAnIoError) {
    test::TempDir dir;
    EXPECT_THROW(RowSpool(dir / "missing"), IoError);
}

}  // namespace
}  // namespace cryoatlas
