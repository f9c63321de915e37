#include "ingest/raw_nrrd_writer.h"

#include <bit>
#include <cerrno>
#include <cstring>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "ingest/nrrd.h"
#include "ingest/raw_decode.h"

namespace cryoatlas::ingest {

namespace {

// The slab's bytes as the file stores them (little endian); a copy only on big-endian hosts.
const uint8_t* littleEndian(const AnyVolume& slab, std::vector<uint8_t>& copy) {
    if constexpr (std::endian::native == std::endian::little) return bytesOf(slab);
    copy = littleEndianBytes(slab);
    return copy.data();
}

}  // namespace

RawNrrdWriter::RawNrrdWriter(const std::filesystem::path& path, VoxelType type, const Dims& dims,
                             const Geometry& geometry)
    : mPath(path), mType(type), mDims(dims) {
    if (voxelCount(dims) <= 0)
        throw UsageError(path.string() + ": cannot write an empty volume (" + formatDims(dims) +
                         ") as NRRD");
    geometry.validate(path.string());
    mFile = std::fopen(path.c_str(), "wb");
    if (!mFile)
        throw IoError(path.string() + ": cannot open the file for writing: " + std::strerror(errno));
    const std::string header = nrrdHeader(type, dims, geometry, NrrdEncoding::Raw);
    if (std::fwrite(header.data(), 1, header.size(), mFile) != header.size())
        throw IoError(path.string() + ": writing the NRRD header failed: " + std::strerror(errno));
    mFileHash.update(header);
    mContentHash.update(volumeHashHeader(type, dims));
}

RawNrrdWriter::~RawNrrdWriter() {
    if (mFile) std::fclose(mFile);
}

void RawNrrdWriter::append(const AnyVolume& slab) {
    const Dims& s = dimsOf(slab);
    if (!mFile) throw UsageError(mPath.string() + ": the NRRD file is already finished");
    if (voxelTypeOf(slab) != mType || s[0] != mDims[0] || s[1] != mDims[1] ||
        mWritten + s[2] > mDims[2])
        throw UsageError(mPath.string() + ": a slab of " + formatDims(s) + " " +
                         std::string(voxelTypeName(voxelTypeOf(slab))) + " at z = " + std::to_string(mWritten) +
                         " does not fit the volume of " + formatDims(mDims) + " " +
                         std::string(voxelTypeName(mType)));
    std::vector<uint8_t> copy;
    const uint8_t* bytes = littleEndian(slab, copy);
    const size_t count = byteCount(slab);
    // The file's bytes and the content hash are two passes over the same voxels: side by side.
    bool written = true;
    parallelInvoke(
        [&] {
            written = std::fwrite(bytes, 1, count, mFile) == count;
            mFileHash.update(bytes, count);
        },
        [&] { mContentHash.update(bytesOf(slab), count); });
    if (!written) throw IoError(mPath.string() + ": writing voxels failed: " + std::strerror(errno));
    mWritten += s[2];
}

RawNrrdWriter::Hashes RawNrrdWriter::finish() {
    if (mWritten != mDims[2])
        throw UsageError(mPath.string() + ": " + std::to_string(mWritten) + " of " +
                         std::to_string(mDims[2]) + " slices written");
    std::FILE* f = mFile;
    mFile = nullptr;
    if (std::fclose(f) != 0)
        throw IoError(mPath.string() + ": writing the NRRD file failed: " + std::strerror(errno));
    return {mFileHash.hex(), mContentHash.hex()};
}

}  // namespace cryoatlas::ingest
