// Raw voxel data, shared by the NRRD, MetaImage and NIfTI readers so that they decode, byte-swap,
// convert and check their data in one place. A reader parses its header into a RawLayout (dims,
// sample type, channels, byte order, optional linear scale) and a Geometry, then hands the bytes
// over from memory, from a file, or as a zlib/gzip stream. The four Volume types are the targets:
// uint8 and uint16 stay as they are, 3-channel uint8 becomes Rgb8, and everything else (signed,
// wider, floating point or scaled) becomes Float32. Sizes are checked against the bytes actually
// present before anything is allocated, because these parsers face hostile and truncated files.
// Also here: the small file helpers (size, prefix, byte ranges, header lines) that the readers
// share. Internal to ingest; not part of its public interface.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "atlas/core/volume.h"
#include "atlas/core/slab_reader.h"

namespace cryoatlas::ingest {

/// Limits every reader applies before allocating: a text header of at most 1 MiB, and at most
/// 2^40 samples along any axis (so hostile headers cannot ask for absurd buffers).
constexpr size_t kMaxHeaderBytes = size_t(1) << 20;
constexpr int64_t kMaxSize = int64_t(1) << 40;

/// Sample types that the file formats store (per channel).
enum class SampleType {
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Float32,
    Float64
};

/// Bytes per sample of a type.
size_t sampleBytes(SampleType t);
/// Lower-case C-like name for messages: "int16", "float64", ...
std::string_view sampleTypeName(SampleType t);

/// value = slope * stored + intercept, in double precision (NIfTI's scl_slope / scl_inter).
struct LinearScale {
    double slope = 1.0;
    double intercept = 0.0;
};

/// How raw voxel data is laid out: x fastest, then y, then z; channels interleaved per voxel.
struct RawLayout {
    Dims dims{0, 0, 0};
    SampleType type = SampleType::UInt8;
    int channels = 1;                  ///< 1 (scalar) or 3 (RGB, which must be UInt8)
    bool bigEndian = false;            ///< byte order of multi-byte samples in the file
    std::optional<LinearScale> scale;  ///< scalar data only; forces Float32
};

/// What to do when more bytes are present than the layout needs.
enum class ExtraBytes { Reject, Allow };

/// The Volume type a layout decodes to. Throws InputError (naming `what`) for 3 channels of
/// anything but UInt8, or a channel count other than 1 or 3.
VoxelType decodedVoxelType(const RawLayout& layout, const std::string& what);

/// Bytes of raw data that the layout needs. Throws InputError naming `what` when a dimension is
/// below 1, the volume exceeds 2^40 voxels, or decodedVoxelType refuses the layout.
int64_t rawByteCount(const RawLayout& layout, const std::string& what);

/// Decodes `bytes` bytes at `data`. Throws InputError naming `what` and both byte counts when
/// there are too few bytes (or too many, with ExtraBytes::Reject), when the geometry is invalid,
/// or when a Float32 result holds NaN or Inf. Threaded over voxels; the result does not depend
/// on the thread count.
AnyVolume decodeRaw(const uint8_t* data, size_t bytes, const RawLayout& layout,
                    const Geometry& geometry, ExtraBytes extra, const std::string& what);

/// Uncompressed voxel data in a file: what a reader's header says, before any voxel is read.
struct RawFileData {
    std::filesystem::path path;
    int64_t offset = 0;  ///< where voxel 0 starts; -1: the file's last rawByteCount bytes (NRRD
                         ///< byte skip -1, MetaImage HeaderSize -1)
    ExtraBytes extra = ExtraBytes::Allow;  ///< bytes after the data
    /// A zlib or gzip stream from `offset` to the end of the file, whose inflated bytes hold
    /// `skip` bytes (a header inside the stream, as in .nii.gz) before voxel 0.
    bool compressed = false;
    uint64_t skip = 0;
    RawLayout layout;
    Geometry geometry;
    std::string what;  ///< names the file in messages
};
/// Like decodeRaw, for the uncompressed data of `d`. Reads in chunks, so memory is the volume
/// plus a few MiB. (Whole reads of compressed data inflate in memory, where the compression
/// ratio bounds what a hostile header may allocate: inflateRaw.)
AnyVolume readRawFile(const RawFileData& d);
/// The same data read slab by slab: the sizes and the geometry are checked when it opens, and
/// each slab reads only its own bytes (memory: the slab plus a few MiB). Compressed data is
/// inflated as the slabs are read in order (a slab before the last one read starts the stream
/// again); a stream that ends early, or runs on past the voxels where the format allows no extra
/// bytes, fails the slab that meets it.
std::unique_ptr<SlabReader> openRawFile(const RawFileData& d);
/// Like decodeRaw, for a zlib or gzip stream that must inflate to exactly rawByteCount bytes.
AnyVolume inflateRaw(const uint8_t* data, size_t bytes, const RawLayout& layout,
                     const Geometry& geometry, const std::string& what);

/// Spacing and unit directions from the three index axes (columns: scanner mm per index step)
/// and an origin. Throws InputError naming `what` for a zero-length or non-finite axis.
Geometry geometryFromAxes(const glm::dmat3& axes, const glm::dvec3& origin,
                          const std::string& what);

/// Reads a T stored in the given byte order at `p` (no alignment needed).
template <typename T>
T loadValue(const uint8_t* p, bool bigEndian) {
    uint8_t b[sizeof(T)];
    std::memcpy(b, p, sizeof(T));
    if (bigEndian != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof(T));
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
}

/// Writes `v` at `p` in the given byte order (the inverse of loadValue).
template <typename T>
void storeValue(uint8_t* p, T v, bool bigEndian) {
    uint8_t b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (bigEndian != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof(T));
    std::memcpy(p, b, sizeof(T));
}

/// The voxel bytes of a volume in little-endian order, the order the writers store (a copy;
/// needed on big-endian hosts only).
std::vector<uint8_t> littleEndianBytes(const AnyVolume& volume);

/// Size of a regular file in bytes. Throws NotFoundError when it does not exist, InputError when
/// it is not a regular file.
uint64_t fileSize(const std::filesystem::path& path);
/// Bytes [offset, offset + count) of a file. Throws InputError naming the file when it is
/// shorter, IoError when reading fails.
std::vector<uint8_t> readFileBytes(const std::filesystem::path& path, uint64_t offset,
                                   uint64_t count);
/// The same into `out` (resized to count), so that a caller reading many files reuses one buffer.
void readFileInto(const std::filesystem::path& path, uint64_t offset, uint64_t count,
                  std::vector<uint8_t>& out);
/// The bytes of a file from `offset` to its end (none when it is shorter).
std::vector<uint8_t> readFileRest(const std::filesystem::path& path, uint64_t offset);
/// At most the first `maxBytes` bytes of a file, as text (for parsing a header).
std::string readFilePrefix(const std::filesystem::path& path, size_t maxBytes);

/// The line of `text` that starts at `pos` (without "\n" or "\r\n") in `line`; returns the
/// position just after it, or npos when `pos` is at the end and no line is left.
size_t nextLine(std::string_view text, size_t pos, std::string_view& line);

}  // namespace cryoatlas::ingest
