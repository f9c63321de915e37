// Raw voxel decoding for the volume file readers. One generic routine pulls the data through a
// source (memory, a file, an inflated stream): when the file layout already is the Volume's
// memory layout (uint8, RGB uint8, native-endian uint16 or float) the bytes go straight into the
// volume; otherwise fixed-size chunks are byte-swapped and converted, so memory stays bounded.
#include "ingest/raw_decode.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <system_error>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "ingest/compression.h"

namespace cryoatlas::ingest {

namespace fs = std::filesystem;

namespace {

constexpr int64_t kMaxVoxels = int64_t(1) << 40;   // as Volume allows
constexpr size_t kChunkSamples = size_t(1) << 20;  // converted at a time (a few MiB)
constexpr int64_t kConvertGrain = int64_t(1) << 16;

std::string layoutText(const RawLayout& l) {
    std::string s = formatDims(l.dims) + " voxels of ";
    if (l.channels != 1) s += std::to_string(l.channels) + " x ";
    return s + std::string(sampleTypeName(l.type));
}

void checkByteCount(uint64_t have, const RawLayout& layout, ExtraBytes extra,
                    const std::string& what) {
    const uint64_t need = uint64_t(rawByteCount(layout, what));
    if (have < need)
        throw InputError(what + ": voxel data is truncated: " + std::to_string(have) +
                         " bytes present, but " + layoutText(layout) + " need " +
                         std::to_string(need) + " bytes");
    if (have > need && extra == ExtraBytes::Reject)
        throw InputError(what + ": voxel data has " + std::to_string(have) +
                         " bytes, more than the " + std::to_string(need) + " bytes that " +
                         layoutText(layout) +
                         " need (are the header's sizes, type or channels wrong?)");
}

bool nativeOrder(const RawLayout& l) {
    return sampleBytes(l.type) == 1 || l.bigEndian == (std::endian::native == std::endian::big);
}

// True when the file's bytes are exactly the Volume's memory, so no conversion is needed.
bool isDirectLayout(const RawLayout& l, VoxelType t) {
    if (l.scale && t != VoxelType::Rgb8) return false;
    switch (t) {
        case VoxelType::UInt8:
        case VoxelType::Rgb8:
            return true;
        case VoxelType::UInt16:
            return nativeOrder(l);
        case VoxelType::Float32:
            return l.type == SampleType::Float32 && nativeOrder(l);
    }
    return false;
}

template <typename F>
void dispatchSample(SampleType t, F&& f) {
    switch (t) {
        case SampleType::Int8:
            return f(int8_t{});
        case SampleType::UInt8:
            return f(uint8_t{});
        case SampleType::Int16:
            return f(int16_t{});
        case SampleType::UInt16:
            return f(uint16_t{});
        case SampleType::Int32:
            return f(int32_t{});
        case SampleType::UInt32:
            return f(uint32_t{});
        case SampleType::Int64:
            return f(int64_t{});
        case SampleType::UInt64:
            return f(uint64_t{});
        case SampleType::Float32:
            return f(float{});
        case SampleType::Float64:
            return f(double{});
    }
}

// Converts n samples at `src` into dst[0..n) (uint16 for a swapped UInt16 file, else float).
template <typename D>
void convertSamples(const uint8_t* src, size_t n, const RawLayout& l, D* dst) {
    dispatchSample(l.type, [&](auto sample) {
        using S = decltype(sample);
        const bool big = l.bigEndian;
        parallelChunks(0, int64_t(n), kConvertGrain, [&](int64_t b, int64_t e) {
            for (int64_t i = b; i < e; ++i) {
                const S v = loadValue<S>(src + size_t(i) * sizeof(S), big);
                if constexpr (std::is_same_v<D, float>) {
                    double d = double(v);
                    if (l.scale) d = l.scale->slope * d + l.scale->intercept;
                    dst[i] = float(d);
                } else {
                    dst[i] = D(v);
                }
            }
        });
    });
}

// zOffset: where v's first slice lies in the file's volume (for slabs); the count is v's.
void checkFinite(const Volume<float>& v, int64_t zOffset, const std::string& what) {
    const float* p = v.data();
    for (int64_t i = 0; i < v.size(); ++i) {
        if (std::isfinite(p[i])) continue;
        int64_t count = 0;
        for (int64_t j = i; j < v.size(); ++j) count += std::isfinite(p[j]) ? 0 : 1;
        const int64_t x = i % v.strideY(), y = (i / v.strideY()) % v.dim(1),
                      z = zOffset + i / v.strideZ();
        throw InputError(what + ": voxel data holds " + std::to_string(count) +
                         " NaN or infinite values (the first at voxel " + std::to_string(x) + "," +
                         std::to_string(y) + "," + std::to_string(z) +
                         "); cryoatlas needs finite voxel values");
    }
}

// The one decoding routine: pull(dst, n) must deliver the next n bytes of raw data, which fill
// `out` (of the layout's decoded type; its dims give the voxel count). zOffset: out's first slice
// in the file's volume, for messages.
template <typename Pull>
void decodeInto(Pull&& pull, const RawLayout& layout, AnyVolume& out, int64_t zOffset,
                const std::string& what) {
    if (isDirectLayout(layout, voxelTypeOf(out))) {
        pull(bytesOf(out), byteCount(out));
    } else {
        const size_t voxels = size_t(voxelCount(dimsOf(out)));
        const size_t bytesPer = sampleBytes(layout.type);
        std::vector<uint8_t> chunk(std::min(voxels, kChunkSamples) * bytesPer);
        std::visit(
            [&](auto& vol) {
                using T = typename std::decay_t<decltype(vol)>::value_type;
                if constexpr (std::is_same_v<T, uint16_t> || std::is_same_v<T, float>) {
                    for (size_t done = 0; done < voxels;) {
                        const size_t n = std::min(kChunkSamples, voxels - done);
                        pull(chunk.data(), n * bytesPer);
                        convertSamples(chunk.data(), n, layout, vol.data() + done);
                        done += n;
                    }
                }
            },
            out);
    }
    if (auto* f = std::get_if<Volume<float>>(&out)) checkFinite(*f, zOffset, what);
}

template <typename Pull>
AnyVolume decodeFrom(Pull&& pull, const RawLayout& layout, const Geometry& geometry,
                     const std::string& what) {
    AnyVolume out = makeVolume(decodedVoxelType(layout, what), layout.dims, geometry);
    decodeInto(pull, layout, out, 0, what);
    return out;
}

Geometry checkedGeometry(const Geometry& g, const std::string& what) {
    g.validate(what);
    return g;
}

std::ifstream openFile(const fs::path& path) {
    fileSize(path);  // NotFoundError / InputError with a clear message
    std::ifstream f(path, std::ios::binary);
    if (!f) throw IoError(path.string() + ": cannot open the file for reading");
    return f;
}

void readExactly(std::ifstream& f, uint8_t* dst, uint64_t n, const fs::path& path) {
    f.read(reinterpret_cast<char*>(dst), std::streamsize(n));
    if (uint64_t(f.gcount()) != n)
        throw InputError(path.string() + ": the file ended early (read " +
                         std::to_string(f.gcount()) + " of " + std::to_string(n) +
                         " bytes; was it changed while being read?)");
}

}  // namespace

size_t sampleBytes(SampleType t) {
    switch (t) {
        case SampleType::Int8:
        case SampleType::UInt8:
            return 1;
        case SampleType::Int16:
        case SampleType::UInt16:
            return 2;
        case SampleType::Int32:
        case SampleType::UInt32:
        case SampleType::Float32:
            return 4;
        case SampleType::Int64:
        case SampleType::UInt64:
        case SampleType::Float64:
            return 8;
    }
    return 1;
}

std::string_view sampleTypeName(SampleType t) {
    switch (t) {
        case SampleType::Int8:
            return "int8";
        case SampleType::UInt8:
            return "uint8";
        case SampleType::Int16:
            return "int16";
        case SampleType::UInt16:
            return "uint16";
        case SampleType::Int32:
            return "int32";
        case SampleType::UInt32:
            return "uint32";
        case SampleType::Int64:
            return "int64";
        case SampleType::UInt64:
            return "uint64";
        case SampleType::Float32:
            return "float32";
        case SampleType::Float64:
            return "float64";
    }
    return "?";
}

VoxelType decodedVoxelType(const RawLayout& layout, const std::string& what) {
    if (layout.channels == 3) {
        if (layout.type != SampleType::UInt8)
            throw InputError(what + ": 3-channel (RGB) data must be 8-bit unsigned, got " +
                             std::string(sampleTypeName(layout.type)));
        return VoxelType::Rgb8;
    }
    if (layout.channels != 1)
        throw InputError(what + ": " + std::to_string(layout.channels) +
                         " channels per voxel; valid: 1 (scalar) or 3 (RGB)");
    if (layout.scale) return VoxelType::Float32;
    if (layout.type == SampleType::UInt8) return VoxelType::UInt8;
    if (layout.type == SampleType::UInt16) return VoxelType::UInt16;
    return VoxelType::Float32;
}

int64_t rawByteCount(const RawLayout& layout, const std::string& what) {
    decodedVoxelType(layout, what);  // refuses bad channel counts before any size is trusted
    int64_t voxels = 1;
    for (int64_t d : layout.dims) {
        if (d < 1 || d > kMaxVoxels || voxels > kMaxVoxels / d)
            throw InputError(what + ": dimensions " + formatDims(layout.dims) +
                             " are invalid; each must be at least 1, and 2^40 voxels at most");
        voxels *= d;
    }
    return voxels * int64_t(sampleBytes(layout.type)) * std::max(layout.channels, 1);
}

AnyVolume decodeRaw(const uint8_t* data, size_t bytes, const RawLayout& layout,
                    const Geometry& geometry, ExtraBytes extra, const std::string& what) {
    checkByteCount(bytes, layout, extra, what);
    size_t pos = 0;
    return decodeFrom(
        [&](uint8_t* dst, size_t n) {
            std::memcpy(dst, data + pos, n);
            pos += n;
        },
        layout, checkedGeometry(geometry, what), what);
}

namespace {

// Where the data of `d` starts in its file, after checking that the file holds it.
uint64_t dataStart(const RawFileData& d) {
    const uint64_t size = fileSize(d.path);
    if (d.offset < 0) {
        checkByteCount(size, d.layout, ExtraBytes::Allow, d.what);
        return size - uint64_t(rawByteCount(d.layout, d.what));
    }
    const auto start = uint64_t(d.offset);
    checkByteCount(size > start ? size - start : 0, d.layout, d.extra, d.what);
    return start;
}

// What both raw readers share: the layout's checks on opening, and a slab's layout and bytes.
class RawReaderBase : public SlabReader {
public:
    explicit RawReaderBase(const RawFileData& d)
        : mData(d),
          mType(decodedVoxelType(d.layout, d.what)),
          mGeometry(checkedGeometry(d.geometry, d.what)) {
        rawByteCount(d.layout, d.what);
    }
    VoxelType type() const override { return mType; }
    const Dims& dims() const override { return mData.layout.dims; }
    Geometry geometry() const override { return mGeometry; }

protected:
    // Checks the slab and returns its layout.
    RawLayout slabLayout(int64_t z0, const AnyVolume& slab) const {
        requireSlabFits(*this, z0, slab, mData.what);
        RawLayout l = mData.layout;
        l.dims = dimsOf(slab);
        return l;
    }
    uint64_t sliceBytes() const {
        const Dims& d = dims();
        return uint64_t(d[0] * d[1]) * uint64_t(mData.layout.channels) *
               sampleBytes(mData.layout.type);
    }

    RawFileData mData;
    VoxelType mType;
    Geometry mGeometry;
};

class RawFileReader final : public RawReaderBase {
public:
    explicit RawFileReader(const RawFileData& d) : RawReaderBase(d), mStart(dataStart(d)) {}
    ~RawFileReader() override {
        if (mHintFd >= 0) ::close(mHintFd);
    }
    void willNeed(int64_t z0, int64_t z1) override {
        z0 = std::clamp<int64_t>(z0, 0, dims()[2]);
        z1 = std::clamp<int64_t>(z1, z0, dims()[2]);
        if (z0 == z1) return;
        if (mHintFd < 0) mHintFd = ::open(mData.path.c_str(), O_RDONLY | O_CLOEXEC);
        if (mHintFd < 0) return;  // only a hint: the read will say what is wrong
        ::posix_fadvise(mHintFd, off_t(mStart + uint64_t(z0) * sliceBytes()),
                        off_t(uint64_t(z1 - z0) * sliceBytes()), POSIX_FADV_WILLNEED);
    }
    void read(int64_t z0, AnyVolume& slab, Progress& progress, bool) override {
        const RawLayout layout = slabLayout(z0, slab);
        std::ifstream f = openFile(mData.path);
        f.seekg(std::streamoff(mStart + uint64_t(z0) * sliceBytes()));
        decodeInto([&](uint8_t* dst, size_t n) { readExactly(f, dst, n, mData.path); }, layout,
                   slab, z0, mData.what);
        progress.advance(layout.dims[2]);
    }

private:
    uint64_t mStart;
    int mHintFd = -1;
};

class CompressedFileReader final : public RawReaderBase {
public:
    using RawReaderBase::RawReaderBase;
    void read(int64_t z0, AnyVolume& slab, Progress& progress, bool) override {
        const RawLayout layout = slabLayout(z0, slab);
        if (!mStream || z0 < mNext) {
            mStream = std::make_unique<InflateFile>(
                mData.path, uint64_t(std::max<int64_t>(0, mData.offset)), mData.what);
            mStream->skip(mData.skip);
            mNext = 0;
        }
        mStream->skip(uint64_t(z0 - mNext) * sliceBytes());
        decodeInto([&](uint8_t* dst, size_t n) { mStream->read(dst, n); }, layout, slab, z0,
                   mData.what);
        mNext = z0 + layout.dims[2];
        if (mNext == dims()[2] && mData.extra == ExtraBytes::Reject) mStream->expectEnd();
        progress.advance(layout.dims[2]);
    }

private:
    std::unique_ptr<InflateFile> mStream;
    int64_t mNext = 0;  // the slice the stream is at
};

}  // namespace

AnyVolume readRawFile(const RawFileData& d) {
    if (d.compressed)
        throw UsageError(d.what + ": readRawFile takes uncompressed data (openRawFile streams it)");
    const uint64_t start = dataStart(d);
    const Geometry g = checkedGeometry(d.geometry, d.what);
    std::ifstream f = openFile(d.path);
    f.seekg(std::streamoff(start));
    return decodeFrom([&](uint8_t* dst, size_t n) { readExactly(f, dst, n, d.path); }, d.layout,
                      g, d.what);
}

std::unique_ptr<SlabReader> openRawFile(const RawFileData& d) {
    if (d.compressed) return std::make_unique<CompressedFileReader>(d);
    return std::make_unique<RawFileReader>(d);
}

AnyVolume inflateRaw(const uint8_t* data, size_t bytes, const RawLayout& layout,
                     const Geometry& geometry, const std::string& what) {
    const int64_t need = rawByteCount(layout, what);
    const Geometry g = checkedGeometry(geometry, what);
    const std::vector<uint8_t> raw = inflateBytes(data, bytes, need, what);
    return decodeRaw(raw.data(), raw.size(), layout, g, ExtraBytes::Reject, what);
}

Geometry geometryFromAxes(const glm::dmat3& axes, const glm::dvec3& origin,
                          const std::string& what) {
    Geometry g;
    g.origin = origin;
    for (int c = 0; c < 3; ++c) {
        // Scaled by the largest component first, so that the squares neither overflow (a
        // spacing of 1e160 mm is finite, and the writers write it) nor underflow.
        const glm::dvec3& v = axes[c];
        const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
        const double len = m > 0.0 && std::isfinite(m) ? m * glm::length(v / m) : m;
        if (!std::isfinite(len) || len <= 0.0)
            throw InputError(what + ": the direction of index axis " + std::to_string(c) +
                             " must be a finite, non-zero vector");
        g.spacing[c] = len;
        g.direction[c] = axes[c] / len;
    }
    return g;
}

uint64_t fileSize(const fs::path& path) {
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (ec || !fs::exists(st)) throw NotFoundError(path.string() + ": no such file");
    if (!fs::is_regular_file(st)) throw InputError(path.string() + ": not a regular file");
    const uintmax_t size = fs::file_size(path, ec);
    if (ec) throw IoError(path.string() + ": cannot read the file size (" + ec.message() + ")");
    return size;
}

void readFileInto(const fs::path& path, uint64_t offset, uint64_t count, std::vector<uint8_t>& out) {
    const uint64_t size = fileSize(path);
    if (offset > size || count > size - offset)
        throw InputError(path.string() + ": the file is truncated: " + std::to_string(size) +
                         " bytes, but " + std::to_string(count) + " bytes are needed from byte " +
                         std::to_string(offset));
    std::ifstream f = openFile(path);
    f.seekg(std::streamoff(offset));
    out.resize(static_cast<size_t>(count));
    readExactly(f, out.data(), count, path);
}

std::vector<uint8_t> littleEndianBytes(const AnyVolume& volume) {
    std::vector<uint8_t> out(byteCount(volume));
    std::visit(
        [&](const auto& vol) {
            using T = typename std::decay_t<decltype(vol)>::value_type;
            if constexpr (std::is_same_v<T, Rgb8>) {
                std::memcpy(out.data(), vol.data(), out.size());
            } else {
                for (int64_t i = 0; i < vol.size(); ++i)
                    storeValue(out.data() + size_t(i) * sizeof(T), vol.data()[i], false);
            }
        },
        volume);
    return out;
}

std::vector<uint8_t> readFileBytes(const fs::path& path, uint64_t offset, uint64_t count) {
    std::vector<uint8_t> out;
    readFileInto(path, offset, count, out);
    return out;
}

std::vector<uint8_t> readFileRest(const fs::path& path, uint64_t offset) {
    const uint64_t size = fileSize(path);
    return readFileBytes(path, std::min(offset, size), size - std::min(offset, size));
}

std::string readFilePrefix(const fs::path& path, size_t maxBytes) {
    const uint64_t size = fileSize(path);
    std::ifstream f = openFile(path);
    std::string out(size_t(std::min<uint64_t>(size, maxBytes)), '\0');
    readExactly(f, reinterpret_cast<uint8_t*>(out.data()), out.size(), path);
    return out;
}

size_t nextLine(std::string_view text, size_t pos, std::string_view& line) {
    if (pos >= text.size()) return std::string_view::npos;
    const size_t nl = text.find('\n', pos);
    const size_t end = nl == std::string_view::npos ? text.size() : nl;
    line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return nl == std::string_view::npos ? text.size() : nl + 1;
}

}  // namespace cryoatlas::ingest
