// RowSpool: scratch storage for the rows of a mask (or any bytes) that a pass writes once, in
// order, and a later pass reads back by ranges: what a recipe run by slabs keeps between the two
// passes of a global step (connected components, 3-D hole filling), whose input cannot be
// recomputed without reading the whole source again. In memory when no directory is given (tests,
// small volumes); otherwise an anonymous file in that directory (unlinked at once, so nothing is
// left behind on a crash), whose pages the kernel may write back and drop, so a 1.6 GB spool of
// the full-resolution Visible Human's mask does not count as the process's memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace cryoatlas {

class RowSpool {
public:
    /// In memory (`dir` empty) or in an anonymous file in `dir`; IoError naming the directory
    /// when the file cannot be made.
    explicit RowSpool(const std::filesystem::path& dir = {});
    ~RowSpool();
    RowSpool(const RowSpool&) = delete;
    RowSpool& operator=(const RowSpool&) = delete;

    /// Appends `bytes` bytes; IoError when the file cannot take them (disk full).
    void append(const void* data, size_t bytes);
    /// Reads bytes [offset, offset + bytes) that were appended; UsageError past the end.
    void read(uint64_t offset, void* data, size_t bytes) const;
    uint64_t size() const { return mSize; }

private:
    std::filesystem::path mDir;
    int mFd = -1;
    uint64_t mSize = 0;
    std::vector<unsigned char> mMemory;
};

}  // namespace cryoatlas
