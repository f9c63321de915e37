// zlib and gzip streams for the volume readers and writers: MetaImage's .zraw is a zlib stream,
// NRRD's "encoding: gzip" and .nii.gz are gzip. inflate() detects which of the two it is given.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace cryoatlas::ingest {

/// Decompresses a zlib or gzip stream (auto-detected). When expectedBytes >= 0 the output must be
/// exactly that long. Throws InputError naming `what` on a corrupt or truncated stream.
std::vector<uint8_t> inflateBytes(const uint8_t* data, size_t bytes, int64_t expectedBytes,
                                  const std::string& what);
/// A zlib or gzip stream (auto-detected) read from a file from `offset` to its end and inflated
/// on demand, in order, with a 1 MiB input buffer: what reading a compressed volume slab by slab
/// needs. Concatenated gzip members are one stream, as in inflateBytes; trailing bytes after the
/// end, a truncated stream and corrupt data are InputErrors naming `what`.
class InflateFile {
public:
    InflateFile(const std::filesystem::path& path, uint64_t offset, std::string what);
    ~InflateFile();
    InflateFile(const InflateFile&) = delete;
    InflateFile& operator=(const InflateFile&) = delete;
    /// The next n inflated bytes; InputError when the stream ends first.
    void read(uint8_t* dst, size_t n);
    /// Skips the next n inflated bytes.
    void skip(uint64_t n);
    /// InputError unless the stream ends here (it would inflate to more than expected).
    void expectEnd();

private:
    struct Impl;
    std::unique_ptr<Impl> m;
};

/// Compresses to a gzip stream at the given zlib level (0..9).
std::vector<uint8_t> gzipBytes(const uint8_t* data, size_t bytes, int level = 6);

}  // namespace cryoatlas::ingest
