// Mask: a binary volume, bit-packed along x. Each row (fixed y, z) is wordsPerRow() 64-bit words,
// bit i of word w being voxel x = 64 w + i; rows are contiguous, y then z, with int64_t strides.
// Padding bits past dims.x are always zero, so whole-word operations (and, or, shifts for
// morphology, popcount) need no edge cases, and equality and hashing are plain word comparisons.
// Segment produces masks, store keeps them and render reads them, so the type lives in core.
// Mask::uninitialised skips the zero fill for producers that write every word themselves (in
// their own threaded loop): on a large mask the fill is a single-threaded pass over the words,
// and on fresh memory it also takes every first-touch page fault on one thread.
#pragma once

#include <bit>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "atlas/core/geometry.h"
#include "atlas/core/uninitialised_allocator.h"
#include "atlas/core/volume.h"

namespace cryoatlas {

class Mask {
public:
    Mask() = default;
    /// An all-false mask. Throws UsageError on negative or overflowing dims.
    explicit Mask(const Dims& dims, const Geometry& geometry = {});
    /// A mask of `dims` whose words are allocated but not written: the caller must write every
    /// word (padding bits zero) before anything else reads the mask. Throws as the constructor.
    static Mask uninitialised(const Dims& dims, const Geometry& geometry = {});

    const Dims& dims() const { return mDims; }
    int64_t dim(int axis) const { return mDims[axis]; }
    int64_t wordsPerRow() const { return mWordsPerRow; }
    int64_t rowCount() const { return mDims[1] * mDims[2]; }
    bool empty() const { return voxelCount(mDims) == 0; }

    uint64_t* row(int64_t y, int64_t z) { return mWords.data() + (y + mDims[1] * z) * mWordsPerRow; }
    const uint64_t* row(int64_t y, int64_t z) const {
        return mWords.data() + (y + mDims[1] * z) * mWordsPerRow;
    }
    uint64_t* words() { return mWords.data(); }
    const uint64_t* words() const { return mWords.data(); }
    int64_t wordCount() const { return int64_t(mWords.size()); }

    bool get(int64_t x, int64_t y, int64_t z) const {
        return (row(y, z)[x >> 6] >> (x & 63)) & 1u;
    }
    void set(int64_t x, int64_t y, int64_t z, bool on) {
        uint64_t& w = row(y, z)[x >> 6];
        const uint64_t bit = uint64_t(1) << (x & 63);
        w = on ? (w | bit) : (w & ~bit);
    }
    bool contains(int64_t x, int64_t y, int64_t z) const {
        return x >= 0 && y >= 0 && z >= 0 && x < mDims[0] && y < mDims[1] && z < mDims[2];
    }
    /// The mask of valid bits for the last word of a row (all ones when dims.x % 64 == 0).
    uint64_t lastWordMask() const {
        return (mDims[0] & 63) ? (uint64_t(1) << (mDims[0] & 63)) - 1 : ~uint64_t(0);
    }

    /// Number of set voxels (popcount over all words).
    int64_t count() const;
    /// Clears padding bits past dims.x (call after raw word writes that may have touched them).
    void clearPadding();

    const Geometry& geometry() const { return mGeometry; }
    Geometry& geometry() { return mGeometry; }

    /// Bits only (not geometry).
    bool sameBits(const Mask& other) const { return mDims == other.mDims && mWords == other.mWords; }

    /// 0/1 bytes <-> bits.
    static Mask fromBytes(const Volume<uint8_t>& bytes);
    Volume<uint8_t> toBytes() const;

private:
    struct NoFill {};
    Mask(const Dims& dims, const Geometry& geometry, NoFill);

    Dims mDims{0, 0, 0};
    int64_t mWordsPerRow = 0;
    Geometry mGeometry;
    std::vector<uint64_t, UninitialisedAllocator<uint64_t>> mWords;
};

/// Rows z0 <= z < z1 of `mask` as a mask of their own (dims.x, dims.y, z1 - z0), with the rows'
/// sub-grid geometry (subGridGeometry). UsageError unless 0 <= z0 <= z1 <= dims.z.
Mask maskRows(const Mask& mask, int64_t z0, int64_t z1);
/// Writes `rows` (of mask's x and y) into `mask` from row z0; UsageError when they do not fit.
void setMaskRows(Mask& mask, const Mask& rows, int64_t z0);

/// Receives a mask's rows in order, as masks of (dims.x, dims.y, depth) voxels starting at row
/// z0 (a mask produced slab by slab, never held whole).
using MaskRowsSink = std::function<void(const Mask& rows, int64_t z0)>;

/// How `after` differs from `before` (same dims): voxels set only in after, only in before, and
/// in both. One popcount pass over the words. UsageError when the dims differ.
struct MaskDelta {
    int64_t added = 0, removed = 0, unchanged = 0;
};
MaskDelta compareMasks(const Mask& before, const Mask& after);

/// Content hash of a mask: SHA-256 over "cryoatlas-mask-v1 XxYxZ\n" and the bit words, row by
/// row (padding bits are always zero); geometry is not hashed.
std::string hashMask(const Mask& mask);
/// What hashMask hashes before the words, for hashing a mask slab by slab.
std::string maskHashHeader(const Dims& dims);

}  // namespace cryoatlas
