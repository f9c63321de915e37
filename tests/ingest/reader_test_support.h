// Helpers for the volume reader tests: voxel values packed in either byte order, gzip, value
// ramps and typed comparisons, so that tests can write NRRD, MetaImage and NIfTI files byte by
// byte and check what comes back.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "atlas/core/volume.h"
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

template <typename T>
inline std::vector<T> ramp(size_t n, double first, double step) {
    std::vector<T> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = T(first + step * double(i));
    return v;
}

template <typename T>
inline void expectTyped(const AnyVolume& any, const std::vector<T>& expected) {
    ASSERT_TRUE(std::holds_alternative<Volume<T>>(any)) << int(voxelTypeOf(any));
    const auto& v = std::get<Volume<T>>(any);
    ASSERT_EQ(size_t(v.size()), expected.size());
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(), v.data()));
}

}  // namespace cryoatlas::ingest
