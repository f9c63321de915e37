// Helpers for the volume reader tests: voxel values packed in either byte order, gzip, value
// ramps, typed comparisons and NIfTI-1 headers, so that tests can write NRRD, MetaImage and
// NIfTI files byte by byte and check what comes back.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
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

// The NIfTI-1 header fields the tests vary; the rest stay zero.
struct NiftiSpec {
    bool big = false;
    std::array<int16_t, 8> dim = {3, 4, 3, 2, 1, 1, 1, 1};
    int16_t datatype = 2;
    std::array<float, 8> pixdim = {1, 1, 1, 1, 0, 0, 0, 0};
    float voxOffset = 352;
    float slope = 0, inter = 0;
    uint8_t units = 2;  // mm
    int16_t qformCode = 0, sformCode = 0;
    std::array<float, 6> quatern = {0, 0, 0, 0, 0, 0};  // b c d, qoffset x y z
    std::array<float, 12> srow = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    int32_t sizeofHdr = 348;
    std::string magic = std::string("n+1\0", 4);
};

inline std::string niftiHeader(const NiftiSpec& s) {
    std::string h(size_t(std::max(s.voxOffset, 348.0f)), '\0');
    auto* p = reinterpret_cast<uint8_t*>(h.data());
    auto put = [&](size_t off, auto v) { storeValue(p + off, v, s.big); };
    put(0, s.sizeofHdr);
    for (size_t i = 0; i < 8; ++i) put(40 + 2 * i, s.dim[i]);
    put(70, s.datatype);
    for (size_t i = 0; i < 8; ++i) put(76 + 4 * i, s.pixdim[i]);
    put(108, s.voxOffset);
    put(112, s.slope);
    put(116, s.inter);
    p[123] = s.units;
    put(252, s.qformCode);
    put(254, s.sformCode);
    for (size_t i = 0; i < 6; ++i) put(256 + 4 * i, s.quatern[i]);
    for (size_t i = 0; i < 12; ++i) put(280 + 4 * i, s.srow[i]);
    std::memcpy(p + 344, s.magic.data(), 4);
    return h;
}

}  // namespace cryoatlas::ingest
