// Helpers for the volume reader tests: voxel values packed in either byte order, and gzip, so
// that tests can write NRRD, MetaImage and NIfTI files byte by byte.
#pragma once

#include <string>
#include <vector>

#include "ingest/compression.h"
#include "ingest/raw_decode.h"

namespace cryoatlas::ingest {

template <typename T>
inline std::string pack(const std::vector<T>& values, bool bigEndian) {
    std::string s(values.size() * sizeof(T), '\0');
    for (size_t i = 0; i < values.size(); ++i)
        storeValue(reinterpret_cast<uint8_t*>(s.data()) + i * sizeof(T), values[i], bigEndian);
    return s;
}

inline std::string gzip(const std::string& s) {
    const auto z = gzipBytes(reinterpret_cast<const uint8_t*>(s.data()), s.size());
    return {z.begin(), z.end()};
}

}  // namespace cryoatlas::ingest
