// The source layout the out-of-core benchmark compares with the raw one: the volume cut into
// bricks of B^3 voxels, each compressed on its own (zstd, or Blosc with byte shuffle of the RGB
// triples), stored brick row by brick row (z, then y, then x) in one file with an in-memory
// index, as chunked formats (Zarr, N5, OpenVDB's Blosc leaves) store volumes. What a reader of
// each layout does, timed with the page cache evicted:
//  - a sweep by z-slabs of B slices (classification, and every recipe by slabs): the raw layout
//    reads the slab's bytes; the bricked one reads the slab's brick row (one contiguous range)
//    and decompresses its bricks into the slab, in parallel;
//  - the bricks a render touched: the raw layout is what the renderer read through its mapped
//    blob (read_bytes, measured by the caller); the bricked one reads and decompresses each
//    B^3 brick that holds a touched 8^3 brick.
// Only the benchmark uses it: it measures whether the project should store sources so.
#pragma once

#include <blosc.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "atlas/core/geometry.h"
#include "atlas/core/parallel.h"
#include "bench_support.h"

namespace cryoatlas::bench {

enum class BrickCodec { Zstd, Blosc };

inline const char* codecName(BrickCodec c) { return c == BrickCodec::Zstd ? "zstd-1" : "blosc-lz4-5, shuffle"; }

struct BrickFile {
    std::filesystem::path path;
    Dims dims{0, 0, 0};
    int64_t brick = 64;
    Dims bricks{0, 0, 0};
    BrickCodec codec = BrickCodec::Zstd;
    std::vector<uint64_t> offset, size;  ///< per brick, in brick order (x fastest)
    uint64_t bytes = 0;
    double writeSeconds = 0;

    int64_t index(int64_t bx, int64_t by, int64_t bz) const { return bx + bricks[0] * (by + bricks[1] * bz); }
    Dims extent(int64_t bx, int64_t by, int64_t bz) const {
        return {std::min(brick, dims[0] - bx * brick), std::min(brick, dims[1] - by * brick),
                std::min(brick, dims[2] - bz * brick)};
    }
};

inline void preadAll(int fd, void* dst, size_t n, uint64_t at) {
    auto* p = static_cast<char*>(dst);
    for (size_t done = 0; done < n;) {
        const ssize_t r = ::pread(fd, p + done, n - done, off_t(at + done));
        if (r <= 0) throw std::runtime_error("pread failed");
        done += size_t(r);
    }
}

inline void evict(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    ::fdatasync(fd);
    ::posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
    ::close(fd);
}

inline std::vector<uint8_t> compressBrick(const std::vector<uint8_t>& raw, BrickCodec codec) {
    std::vector<uint8_t> out;
    if (codec == BrickCodec::Zstd) {
        out.resize(ZSTD_compressBound(raw.size()));
        out.resize(ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), 1));
    } else {
        out.resize(raw.size() + BLOSC_MAX_OVERHEAD);
        const int n = blosc_compress_ctx(5, BLOSC_SHUFFLE, 3, raw.size(), raw.data(), out.data(),
                                         out.size(), "lz4", 0, 1);
        if (n <= 0) throw std::runtime_error("blosc_compress_ctx failed");
        out.resize(size_t(n));
    }
    return out;
}

inline void decompressBrick(const uint8_t* src, size_t n, std::vector<uint8_t>& raw, BrickCodec codec) {
    if (codec == BrickCodec::Zstd) {
        if (ZSTD_isError(ZSTD_decompress(raw.data(), raw.size(), src, n)))
            throw std::runtime_error("zstd decompression failed");
    } else if (blosc_decompress_ctx(src, raw.data(), raw.size(), 1) < 0) {
        throw std::runtime_error("blosc decompression failed");
    }
}

/// Writes the raw RGB volume at `voxelsAt` in `rawFile` as bricks; reads it by slabs of B slices.
inline BrickFile writeBricks(const std::filesystem::path& rawFile, uint64_t voxelsAt, const Dims& dims,
                             int64_t brick, BrickCodec codec, const std::filesystem::path& out) {
    BrickFile f;
    f.path = out;
    f.dims = dims;
    f.brick = brick;
    f.codec = codec;
    for (int a = 0; a < 3; ++a) f.bricks[a] = (dims[a] + brick - 1) / brick;
    f.offset.resize(size_t(f.bricks[0] * f.bricks[1] * f.bricks[2]));
    f.size.resize(f.offset.size());
    const auto t0 = std::chrono::steady_clock::now();
    const int in = ::open(rawFile.c_str(), O_RDONLY);
    const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const uint64_t slice = uint64_t(dims[0] * dims[1]) * 3;
    std::vector<uint8_t> slab(size_t(slice * uint64_t(brick)));
    const int64_t perRow = f.bricks[0] * f.bricks[1];
    std::vector<std::vector<uint8_t>> packed(static_cast<size_t>(perRow));
    for (int64_t bz = 0; bz < f.bricks[2]; ++bz) {
        const int64_t z0 = bz * brick, nz = std::min(brick, dims[2] - z0);
        preadAll(in, slab.data(), size_t(slice * uint64_t(nz)), voxelsAt + uint64_t(z0) * slice);
        parallelFor(0, perRow, 1, [&](int64_t b) {
            const int64_t bx = b % f.bricks[0], by = b / f.bricks[0];
            const Dims e = f.extent(bx, by, bz);
            std::vector<uint8_t> raw(size_t(e[0] * e[1] * e[2] * 3));
            for (int64_t z = 0; z < e[2]; ++z)
                for (int64_t y = 0; y < e[1]; ++y)
                    std::copy_n(slab.data() + (uint64_t(z) * slice + uint64_t((by * brick + y) * dims[0] + bx * brick) * 3),
                                size_t(e[0] * 3), raw.data() + size_t((z * e[1] + y) * e[0] * 3));
            packed[size_t(b)] = compressBrick(raw, codec);
        });
        for (int64_t b = 0; b < perRow; ++b) {
            const size_t i = size_t(perRow * bz + b);
            f.offset[i] = f.bytes;
            f.size[i] = packed[size_t(b)].size();
            if (::write(fd, packed[size_t(b)].data(), packed[size_t(b)].size()) != ssize_t(f.size[i]))
                throw std::runtime_error("write failed: " + out.string());
            f.bytes += f.size[i];
        }
        ::posix_fadvise(in, off_t(voxelsAt + uint64_t(z0) * slice), off_t(slice * uint64_t(nz)),
                        POSIX_FADV_DONTNEED);
    }
    ::fsync(fd);
    ::close(fd);
    ::close(in);
    f.writeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    evict(out);
    return f;
}

/// Seconds to sweep the raw volume by slabs of `depth` slices into one reused buffer.
inline double sweepRaw(const std::filesystem::path& rawFile, uint64_t voxelsAt, const Dims& dims, int64_t depth) {
    evict(rawFile);
    const auto t0 = std::chrono::steady_clock::now();
    const int fd = ::open(rawFile.c_str(), O_RDONLY);
    const uint64_t slice = uint64_t(dims[0] * dims[1]) * 3;
    std::vector<uint8_t> slab(size_t(slice * uint64_t(depth)));
    for (int64_t z0 = 0; z0 < dims[2]; z0 += depth) {
        const int64_t nz = std::min(depth, dims[2] - z0);
        preadAll(fd, slab.data(), size_t(slice * uint64_t(nz)), voxelsAt + uint64_t(z0) * slice);
    }
    ::close(fd);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Seconds to sweep the bricked volume by slabs of B slices: each brick row read in one go and
/// its bricks decompressed into the slab in parallel.
inline double sweepBricks(const BrickFile& f) {
    evict(f.path);
    const auto t0 = std::chrono::steady_clock::now();
    const int fd = ::open(f.path.c_str(), O_RDONLY);
    const uint64_t slice = uint64_t(f.dims[0] * f.dims[1]) * 3;
    std::vector<uint8_t> slab(size_t(slice * uint64_t(f.brick))), packed;
    const int64_t perRow = f.bricks[0] * f.bricks[1];
    for (int64_t bz = 0; bz < f.bricks[2]; ++bz) {
        const size_t first = size_t(perRow * bz), last = first + size_t(perRow) - 1;
        const uint64_t at = f.offset[first], n = f.offset[last] + f.size[last] - at;
        packed.resize(size_t(n));
        preadAll(fd, packed.data(), size_t(n), at);
        parallelFor(0, perRow, 1, [&](int64_t b) {
            const int64_t bx = b % f.bricks[0], by = b / f.bricks[0];
            const Dims e = f.extent(bx, by, bz);
            std::vector<uint8_t> raw(size_t(e[0] * e[1] * e[2] * 3));
            const size_t i = first + size_t(b);
            decompressBrick(packed.data() + (f.offset[i] - at), size_t(f.size[i]), raw, f.codec);
            for (int64_t z = 0; z < e[2]; ++z)
                for (int64_t y = 0; y < e[1]; ++y)
                    std::copy_n(raw.data() + size_t((z * e[1] + y) * e[0] * 3), size_t(e[0] * 3),
                                slab.data() + (uint64_t(z) * slice + uint64_t((by * f.brick + y) * f.dims[0] + bx * f.brick) * 3));
        });
    }
    ::close(fd);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct BrickFetch {
    int64_t bricks = 0;
    uint64_t bytes = 0;
    double seconds = 0;
};

/// Reads the 8^3 bricks `touched` from the raw layout as the renderer does: the blob mapped with
/// MADV_RANDOM, one byte of each of a brick's 64 rows touched (each row's page faults in).
inline BrickFetch fetchRawBricks(const std::filesystem::path& rawFile, uint64_t voxelsAt,
                                 const Dims& dims, const std::vector<Dims>& touched) {
    evict(rawFile);
    BrickFetch r;
    r.bricks = int64_t(touched.size());
    const int fd = ::open(rawFile.c_str(), O_RDONLY);
    const uint64_t fileBytes = uint64_t(std::filesystem::file_size(rawFile));
    void* map = ::mmap(nullptr, fileBytes, PROT_READ, MAP_SHARED, fd, 0);
    ::madvise(map, fileBytes, MADV_RANDOM);
    const auto* voxels = static_cast<const volatile uint8_t*>(map) + voxelsAt;
    const int64_t before = readBytesSoFar();
    const auto t0 = std::chrono::steady_clock::now();
    std::atomic<uint64_t> sum{0};  // the bytes read, summed so that no read is optimised away
    parallelFor(0, int64_t(touched.size()), 64, [&](int64_t k) {
        const Dims& t = touched[size_t(k)];
        uint64_t s = 0;
        for (int64_t z = t[2] * 8; z < std::min(dims[2], t[2] * 8 + 8); ++z)
            for (int64_t y = t[1] * 8; y < std::min(dims[1], t[1] * 8 + 8); ++y)
                s += voxels[(uint64_t(z) * uint64_t(dims[1]) + uint64_t(y)) * uint64_t(dims[0]) * 3 +
                            uint64_t(t[0]) * 24];
        sum += s;
    });
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.bytes = uint64_t(readBytesSoFar() - before) + (sum.load() & 0);
    ::munmap(map, fileBytes);
    ::close(fd);
    return r;
}

/// Reads and decompresses every B^3 brick that holds one of `touched` (8^3 brick coordinates),
/// in file order, in parallel.
inline BrickFetch fetchBricks(const BrickFile& f, const std::vector<Dims>& touched) {
    std::set<int64_t> need;
    for (const Dims& t : touched)
        need.insert(f.index(t[0] * 8 / f.brick, t[1] * 8 / f.brick, t[2] * 8 / f.brick));
    const std::vector<int64_t> list(need.begin(), need.end());
    evict(f.path);
    BrickFetch r;
    r.bricks = int64_t(list.size());
    const auto t0 = std::chrono::steady_clock::now();
    const int fd = ::open(f.path.c_str(), O_RDONLY);
    std::atomic<uint64_t> bytes{0};
    parallelFor(0, int64_t(list.size()), 4, [&](int64_t k) {
        const size_t i = size_t(list[size_t(k)]);
        std::vector<uint8_t> packed(size_t(f.size[i])), raw(size_t(f.brick * f.brick * f.brick * 3));
        preadAll(fd, packed.data(), packed.size(), f.offset[i]);
        const int64_t bx = int64_t(i) % f.bricks[0], by = (int64_t(i) / f.bricks[0]) % f.bricks[1],
                      bz = int64_t(i) / (f.bricks[0] * f.bricks[1]);
        const Dims e = f.extent(bx, by, bz);
        raw.resize(size_t(e[0] * e[1] * e[2] * 3));
        decompressBrick(packed.data(), packed.size(), raw, f.codec);
        bytes += packed.size();
    });
    ::close(fd);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.bytes = bytes;
    return r;
}

}  // namespace cryoatlas::bench
