#include "atlas/core/mask.h"

#include <algorithm>

#include "atlas/core/bit_count.h"
#include "atlas/core/error.h"
#include "atlas/core/hash.h"

namespace cryoatlas {

Mask::Mask(const Dims& dims, const Geometry& geometry, NoFill)
    : mDims(dims), mGeometry(geometry) {
    for (int64_t v : dims)
        if (v < 0) throw UsageError("mask dimensions " + formatDims(dims) + " are negative");
    if (voxelCount(dims) > (int64_t(1) << 40) || (dims[0] && dims[1] && dims[2] &&
                                                   voxelCount(dims) / dims[0] / dims[1] != dims[2]))
        throw UsageError("mask dimensions " + formatDims(dims) + " are too large");
    mWordsPerRow = (dims[0] + 63) / 64;
    mWords.resize(size_t(mWordsPerRow * dims[1] * dims[2]));  // default-initialised: unwritten
}

Mask::Mask(const Dims& dims, const Geometry& geometry) : Mask(dims, geometry, NoFill{}) {
    std::fill(mWords.begin(), mWords.end(), uint64_t(0));
}

Mask Mask::uninitialised(const Dims& dims, const Geometry& geometry) {
    return Mask(dims, geometry, NoFill{});
}

int64_t Mask::count() const { return countBits(mWords.data(), mWords.size()); }

void Mask::clearPadding() {
    if (mWordsPerRow == 0) return;
    const uint64_t m = lastWordMask();
    for (int64_t r = 0; r < rowCount(); ++r) mWords[size_t(r * mWordsPerRow + mWordsPerRow - 1)] &= m;
}

Mask Mask::fromBytes(const Volume<uint8_t>& bytes) {
    Mask m(bytes.dims(), bytes.geometry());
    for (int64_t z = 0; z < m.mDims[2]; ++z)
        for (int64_t y = 0; y < m.mDims[1]; ++y) {
            const uint8_t* src = &bytes(0, y, z);
            uint64_t* dst = m.row(y, z);
            for (int64_t x = 0; x < m.mDims[0]; ++x)
                if (src[x]) dst[x >> 6] |= uint64_t(1) << (x & 63);
        }
    return m;
}

Volume<uint8_t> Mask::toBytes() const {
    Volume<uint8_t> v(mDims, 0, mGeometry);
    for (int64_t z = 0; z < mDims[2]; ++z)
        for (int64_t y = 0; y < mDims[1]; ++y) {
            const uint64_t* src = row(y, z);
            uint8_t* dst = &v(0, y, z);
            for (int64_t x = 0; x < mDims[0]; ++x) dst[x] = uint8_t((src[x >> 6] >> (x & 63)) & 1u);
        }
    return v;
}

Mask maskRows(const Mask& mask, int64_t z0, int64_t z1) {
    if (z0 < 0 || z0 > z1 || z1 > mask.dim(2))
        throw UsageError("rows " + std::to_string(z0) + " .. " + std::to_string(z1) +
                         " do not lie in a mask of " + formatDims(mask.dims()));
    Mask out = Mask::uninitialised({mask.dim(0), mask.dim(1), z1 - z0},
                                   subGridGeometry(mask.geometry(), {0, 0, z0}));
    const int64_t slice = mask.wordsPerRow() * mask.dim(1);
    std::copy(mask.words() + z0 * slice, mask.words() + z1 * slice, out.words());
    return out;
}

void setMaskRows(Mask& mask, const Mask& rows, int64_t z0) {
    if (rows.dim(0) != mask.dim(0) || rows.dim(1) != mask.dim(1) || z0 < 0 ||
        z0 + rows.dim(2) > mask.dim(2))
        throw UsageError("rows of " + formatDims(rows.dims()) + " at z = " + std::to_string(z0) +
                         " do not fit a mask of " + formatDims(mask.dims()));
    std::copy(rows.words(), rows.words() + rows.wordCount(), mask.row(0, z0));
}

std::string maskHashHeader(const Dims& dims) {
    return "cryoatlas-mask-v1 " + formatDims(dims) + "\n";
}

std::string hashMask(const Mask& mask) {
    Sha256 h;
    h.update(maskHashHeader(mask.dims()));
    // Words are stored little-endian on every platform this builds for (x86-64, aarch64).
    h.update(mask.words(), size_t(mask.wordCount()) * sizeof(uint64_t));
    return h.hex();
}

CRYOATLAS_POPCNT_CLONES MaskDelta compareMasks(const Mask& before, const Mask& after) {
    if (before.dims() != after.dims())
        throw UsageError("masks on a " + formatDims(before.dims()) + " and a " +
                         formatDims(after.dims()) + " grid cannot be compared voxel by voxel");
    MaskDelta d;
    for (int64_t i = 0; i < before.wordCount(); ++i) {
        const uint64_t a = before.words()[i], b = after.words()[i];
        d.added += std::popcount(b & ~a);
        d.removed += std::popcount(a & ~b);
        d.unchanged += std::popcount(a & b);
    }
    return d;
}

}  // namespace cryoatlas
