// Halo tiles: the driver of the separable, three-pass filters on bit-packed masks (the distance
// transform of margin.h, the Gaussian of smoothing.h) that must not hold a full-volume array of
// floating-point values.
//
// The volume is cut into 3-D tiles. A tile's interior is the box of output voxels it writes; its
// x extent is a multiple of 64, so every tile writes whole 64-bit words of the output rows and
// tiles never share a word (no races, no atomics). Its haloed box is the interior grown by
// halo[a] voxels per axis and clipped to the volume: everything the filter needs to read. A
// filter runs its x pass over the haloed rows, keeping only the interior x; its y pass over the
// haloed y, keeping the interior y; its z pass over the haloed z, writing the interior. Its one
// large buffer is then interior x * interior y * haloed z values, and its work per tile is
//   cx * Tx * Ly * Lz  +  cy * Tx * Ty * Lz  +  cz * Tx * Ty * Tz
// (T interior, L haloed lengths, c the costs per value of the passes). chooseHaloTiling picks
// the tile size that minimises that work summed over the tiles (plus a fixed cost per tile),
// among powers of two (and the full extent) whose buffers fit a fixed budget: the overlap of the
// haloes is then a small multiple of the volume for a small halo, and the largest tiles the
// budget allows keep it bounded for a large one (at worst the halo spans the volume and each
// tile reads it all). The choice depends on dims, halo and costs only, never on threads, and
// tiles run through parallelFor (one tile per chunk), so a filter whose per-voxel result does
// not depend on the tile boundaries gives a result that is identical for any thread count.
#pragma once

#include <cstdint>

#include "atlas/core/mask.h"
#include "atlas/core/parallel.h"
#include "segment/voxel_box.h"

namespace cryoatlas::segment {

/// One tile: the box it writes, and that box grown by the halo and clipped to the volume (what
/// it may read). interior.begin[0] is a multiple of 64; interior.end[0] is one too or dims.x.
struct HaloTile {
    VoxelBox interior;
    VoxelBox haloed;
};

/// A cut of a volume into tiles of `tileSize` interior voxels (the last tile along an axis may be
/// smaller), each with `halo` voxels on every side. Tiles are numbered x fastest, then y, z.
class HaloTiling {
public:
    /// Throws UsageError unless dims >= 0, halo >= 0, tileSize >= 1 and tileSize.x % 64 == 0.
    /// `estimatedWork` is what chooseHaloTiling reports (0 when not estimated).
    HaloTiling(const Dims& dims, const Dims& halo, const Dims& tileSize, double estimatedWork = 0);

    const Dims& dims() const { return mDims; }
    const Dims& halo() const { return mHalo; }
    const Dims& tileSize() const { return mTileSize; }
    /// Tiles along axis a (0 for an empty volume).
    int64_t tilesAlong(int a) const { return mCount[size_t(a)]; }
    int64_t tileCount() const { return mCount[0] * mCount[1] * mCount[2]; }
    /// Tile `index` in [0, tileCount()). Pure.
    HaloTile tile(int64_t index) const;
    /// The largest haloed length along axis a of any tile (the buffer sizes a filter needs).
    int64_t maxHaloedLength(int a) const;
    /// The work chooseHaloTiling estimated for this tiling (see the file comment), in units of
    /// the costs it was given; 0 when not estimated.
    double estimatedWork() const { return mWork; }

private:
    Dims mDims, mHalo, mTileSize, mCount;
    double mWork = 0;
};

/// Relative costs of a three-pass separable filter, for chooseHaloTiling, per value each pass
/// produces: the x pass produces (interior x, haloed y, haloed z) values, the y pass (interior x,
/// interior y, haloed z) and the z pass (interior x, interior y, interior z). Work that scales
/// with a pass's input (an envelope built over the haloed length) is counted with the pass
/// before. bytesPerValue is the size of one buffered value.
struct SeparableCost {
    double x = 1;
    double y = 1;
    double z = 1;
    int64_t bytesPerValue = 8;
};

/// Default budget for one tile's buffers (bytes); a filter holds one tile per worker thread.
constexpr int64_t kHaloTileBudgetBytes = int64_t(8) << 20;

/// The bytes of the buffers of one tile of `size` (interior), given the haloed lengths: the
/// Tx * Ty * Lz buffer, a Tx * Ly slice and a Tx * Ty plane of values. Pure.
int64_t haloTileBytes(const Dims& size, const Dims& haloedLength, int64_t bytesPerValue);

/// The tiling of `dims` with `halo` whose estimated work (see the file comment) is smallest among
/// tile sizes with buffers within `budgetBytes` (the smallest tile, 64 x 8 x 8, when none fits).
/// Deterministic: depends only on its arguments. Pure; O(log^3 dims).
HaloTiling chooseHaloTiling(const Dims& dims, const Dims& halo, const SeparableCost& cost,
                            int64_t budgetBytes = kHaloTileBudgetBytes);

/// Calls fn(const HaloTile&) for every tile of `tiling`, one tile per parallel chunk (inline when
/// threaded = false). fn must write only the words of its tile's interior.
template <typename Fn>
void forEachHaloTile(const HaloTiling& tiling, Fn&& fn, bool threaded = true) {
    parallelFor(
        0, tiling.tileCount(), 1, [&](int64_t i) { fn(tiling.tile(i)); }, threaded);
}

/// Whether `box` (inside the volume) holds a set voxel, or with `complement` an unset voxel.
/// Word operations, O(box words). Pure.
bool boxHasAny(const Mask& mask, const VoxelBox& box, bool complement = false);

/// Sets every voxel of `box` (inside the volume) in `mask`. Touches only the words that hold
/// voxels of the box, so it is race-free for the interiors of distinct tiles.
void setBox(Mask& mask, const VoxelBox& box);

/// The bits of word `w` of a row that lie in [x0, x1) (x1 > x0 >= 0). Pure.
inline uint64_t wordRangeMask(int64_t w, int64_t x0, int64_t x1) {
    const int64_t lo = w << 6;
    uint64_t m = ~uint64_t(0);
    if (x0 > lo) m &= ~uint64_t(0) << (x0 - lo);
    if (x1 < lo + 64) m &= (uint64_t(1) << (x1 - lo)) - 1;
    return m;
}

}  // namespace cryoatlas::segment
