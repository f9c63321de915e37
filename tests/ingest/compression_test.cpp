// zlib/gzip streams: round trips, auto-detection of zlib vs gzip, exact expected sizes, and the
// refusals that protect the readers from corrupt, truncated and "zip bomb" headers.
#include <gtest/gtest.h>

#include <numeric>
#include <random>

#include "atlas/core/error.h"
#include "ingest/compression.h"

namespace cryoatlas::ingest {
namespace {

std::vector<uint8_t> someBytes(size_t n, uint32_t seed = 7) {
    std::mt19937 rng(seed);
    std::vector<uint8_t> v(n);
    // Half random, half runs, so that deflate has something to do.
    for (size_t i = 0; i < n; ++i) v[i] = i % 512 < 256 ? uint8_t(rng()) : uint8_t(i / 512);
    return v;
}

// A zlib stream made by hand from "stored" (uncompressed) deflate blocks: header 78 01, blocks,
// then the Adler-32 of the data, big-endian.
std::vector<uint8_t> storedZlib(const std::vector<uint8_t>& data) {
    std::vector<uint8_t> z = {0x78, 0x01};
    size_t pos = 0;
    do {
        const size_t n = std::min<size_t>(data.size() - pos, 65535);
        const bool last = pos + n == data.size();
        z.push_back(last ? 1 : 0);
        z.push_back(uint8_t(n & 0xff));
        z.push_back(uint8_t(n >> 8));
        z.push_back(uint8_t(~n & 0xff));
        z.push_back(uint8_t((~n >> 8) & 0xff));
        z.insert(z.end(), data.begin() + std::ptrdiff_t(pos),
                 data.begin() + std::ptrdiff_t(pos + n));
        pos += n;
    } while (pos < data.size());
    uint32_t a = 1, b = 0;
    for (uint8_t c : data) {
        a = (a + c) % 65521;
        b = (b + a) % 65521;
    }
    const uint32_t adler = (b << 16) | a;
    for (int s = 24; s >= 0; s -= 8) z.push_back(uint8_t(adler >> s));
    return z;
}

TEST(Compression, GzipRoundTripsAtEveryLevelAndSize) {
    for (size_t n : {size_t(0), size_t(1), size_t(1000), size_t(300000)}) {
        const auto data = someBytes(n);
        for (int level : {0, 1, 6, 9}) {
            const auto gz = gzipBytes(data.data(), data.size(), level);
            ASSERT_GE(gz.size(), 18u);
            EXPECT_EQ(gz[0], 0x1f);
            EXPECT_EQ(gz[1], 0x8b);
            EXPECT_EQ(inflateBytes(gz.data(), gz.size(), int64_t(n), "t"), data);
            EXPECT_EQ(inflateBytes(gz.data(), gz.size(), -1, "t"), data);
        }
    }
}

TEST(Compression, DetectsZlibStreams) {
    const auto data = someBytes(70000);  // more than one stored block
    const auto z = storedZlib(data);
    EXPECT_EQ(inflateBytes(z.data(), z.size(), int64_t(data.size()), "t"), data);
    EXPECT_EQ(inflateBytes(z.data(), z.size(), -1, "t"), data);
}

TEST(Compression, ReadsConcatenatedGzipMembers) {
    const auto a = someBytes(5000, 1), b = someBytes(3000, 2);
    auto gz = gzipBytes(a.data(), a.size());
    const auto gzb = gzipBytes(b.data(), b.size());
    gz.insert(gz.end(), gzb.begin(), gzb.end());
    auto both = a;
    both.insert(both.end(), b.begin(), b.end());
    EXPECT_EQ(inflateBytes(gz.data(), gz.size(), int64_t(both.size()), "t"), both);
}

TEST(Compression, RefusesWrongExpectedSizes) {
    const auto data = someBytes(10000);
    const auto gz = gzipBytes(data.data(), data.size());
    EXPECT_THROW(inflateBytes(gz.data(), gz.size(), 9999, "t"), InputError);
    EXPECT_THROW(inflateBytes(gz.data(), gz.size(), 10001, "t"), InputError);
    EXPECT_THROW(inflateBytes(gz.data(), gz.size(), 0, "t"), InputError);
}

TEST(Compression, RefusesTruncatedCorruptAndTrailingData) {
    const auto data = someBytes(50000);
    const auto gz = gzipBytes(data.data(), data.size());
    for (size_t keep : {gz.size() - 1, gz.size() - 8, gz.size() / 2, size_t(10), size_t(1)})
        EXPECT_THROW(inflateBytes(gz.data(), keep, -1, "t"), InputError) << keep;
    auto corrupt = gz;
    for (size_t i = 20; i < 60; ++i) corrupt[i] ^= 0x5a;
    EXPECT_THROW(inflateBytes(corrupt.data(), corrupt.size(), int64_t(data.size()), "t"),
                 InputError);
    auto badCrc = gz;
    badCrc[gz.size() - 6] ^= 1;  // CRC-32 in the gzip trailer
    EXPECT_THROW(inflateBytes(badCrc.data(), badCrc.size(), -1, "t"), InputError);
    auto trailing = gz;
    trailing.push_back(0);
    EXPECT_THROW(inflateBytes(trailing.data(), trailing.size(), -1, "t"), InputError);
    const auto junk = someBytes(1000, 99);
    EXPECT_THROW(inflateBytes(junk.data(), junk.size(), -1, "t"), InputError);
    EXPECT_THROW(inflateBytes(nullptr, 0, -1, "t"), InputError);
}

TEST(Compression, RefusesImpossibleRatiosBeforeAllocating) {
    const std::vector<uint8_t> zeros(100000, 0);
    const auto gz = gzipBytes(zeros.data(), zeros.size(), 9);
    // A header that claims a terabyte from a few hundred bytes is refused up front.
    EXPECT_THROW(inflateBytes(gz.data(), gz.size(), int64_t(1) << 40, "t"), InputError);
    try {
        inflateBytes(gz.data(), gz.size(), int64_t(1) << 40, "vol.nrrd");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("vol.nrrd"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace cryoatlas::ingest
