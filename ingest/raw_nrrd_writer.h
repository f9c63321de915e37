// Writing a raw NRRD file slab by slab, for volumes larger than memory: the header (the one
// writeNrrd writes, so the bytes equal writeNrrd's with NrrdEncoding::Raw) goes first, then each
// slab of consecutive slices as it arrives, while the SHA-256 of the file's bytes and the
// volume's content hash (hashVolume's) are computed as they pass, so nothing is read back.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>

#include "atlas/core/hash.h"
#include "atlas/core/volume.h"

namespace cryoatlas::ingest {

class RawNrrdWriter {
public:
    /// Creates (truncates) `path` and writes the header. Throws UsageError for an empty volume or
    /// invalid geometry, IoError when the file cannot be written.
    RawNrrdWriter(const std::filesystem::path& path, VoxelType type, const Dims& dims,
                  const Geometry& geometry = {});
    ~RawNrrdWriter();
    RawNrrdWriter(const RawNrrdWriter&) = delete;
    RawNrrdWriter& operator=(const RawNrrdWriter&) = delete;

    /// Appends the next slices. UsageError when the slab's type or x, y size differ, or when it
    /// runs past the last slice; IoError when writing fails.
    void append(const AnyVolume& slab);
    /// Slices written so far.
    int64_t slices() const { return mWritten; }

    struct Hashes {
        std::string file;     ///< SHA-256 of the file's bytes (its blob name)
        std::string content;  ///< hashVolume of the volume written
    };
    /// Flushes and closes the file. UsageError unless every slice was written; IoError when
    /// closing fails.
    Hashes finish();

private:
    std::filesystem::path mPath;
    VoxelType mType;
    Dims mDims;
    std::FILE* mFile = nullptr;
    Sha256 mFileHash, mContentHash;
    int64_t mWritten = 0;
};

}  // namespace cryoatlas::ingest
