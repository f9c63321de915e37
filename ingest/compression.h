// zlib and gzip streams for the volume readers and writers: MetaImage's .zraw is a zlib stream,
// NRRD's "encoding: gzip" and .nii.gz are gzip. inflate() detects which of the two it is given.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cryoatlas::ingest {

/// Decompresses a zlib or gzip stream (auto-detected). When expectedBytes >= 0 the output must be
/// exactly that long. Throws InputError naming `what` on a corrupt or truncated stream.
std::vector<uint8_t> inflateBytes(const uint8_t* data, size_t bytes, int64_t expectedBytes,
                                  const std::string& what);
/// Compresses to a gzip stream at the given zlib level (0..9).
std::vector<uint8_t> gzipBytes(const uint8_t* data, size_t bytes, int level = 6);

}  // namespace cryoatlas::ingest
