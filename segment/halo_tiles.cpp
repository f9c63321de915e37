#include "segment/halo_tiles.h"

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "atlas/core/error.h"

namespace cryoatlas::segment {

namespace {

// Per-tile fixed cost (setup, fast-path scans), in units of one value of a pass: keeps the
// chooser away from many tiny tiles when the halo is small.
constexpr double kPerTileCost = 4096;

// Sum over the tiles along one axis of the interior and of the haloed lengths.
struct AxisSums {
    double interior = 0, haloed = 0;
    int64_t tiles = 0, maxHaloed = 0;
};

AxisSums axisSums(int64_t n, int64_t halo, int64_t size) {
    AxisSums s;
    for (int64_t b = 0; b < n; b += size) {
        const int64_t e = std::min(n, b + size);
        const int64_t hb = std::max<int64_t>(0, b - halo), he = std::min(n, e + halo);
        s.interior += double(e - b);
        s.haloed += double(he - hb);
        s.maxHaloed = std::max(s.maxHaloed, he - hb);
        ++s.tiles;
    }
    return s;
}

// Candidate interior sizes along an axis: powers of two from `first` (times 64 along x) below
// the extent, then the extent itself (rounded up to 64 along x).
std::vector<int64_t> candidates(int64_t n, int64_t first, int64_t quantum) {
    const int64_t full = std::max(quantum, (n + quantum - 1) / quantum * quantum);
    std::vector<int64_t> out;
    for (int64_t s = first; s < full; s *= 2) out.push_back(s);
    out.push_back(full);
    return out;
}

}  // namespace

HaloTiling::HaloTiling(const Dims& dims, const Dims& halo, const Dims& tileSize,
                       double estimatedWork)
    : mDims(dims), mHalo(halo), mTileSize(tileSize), mCount{0, 0, 0}, mWork(estimatedWork) {
    for (int a = 0; a < 3; ++a)
        if (dims[a] < 0 || halo[a] < 0 || tileSize[a] < 1)
            throw UsageError("halo tiling: dims " + formatDims(dims) + ", halo " +
                             formatDims(halo) + ", tile size " + formatDims(tileSize) +
                             " must be >= 0, >= 0 and >= 1");
    if (tileSize[0] % 64 != 0)
        throw UsageError("halo tiling: tile size along x " + std::to_string(tileSize[0]) +
                         " must be a multiple of 64 (tiles write whole mask words)");
    if (voxelCount(dims) == 0) return;
    for (int a = 0; a < 3; ++a) mCount[size_t(a)] = (dims[a] + tileSize[a] - 1) / tileSize[a];
}

HaloTile HaloTiling::tile(int64_t index) const {
    const int64_t i[3] = {index % mCount[0], (index / mCount[0]) % mCount[1],
                          index / (mCount[0] * mCount[1])};
    HaloTile t;
    for (int a = 0; a < 3; ++a) {
        t.interior.begin[a] = i[a] * mTileSize[a];
        t.interior.end[a] = std::min(mDims[a], t.interior.begin[a] + mTileSize[a]);
        t.haloed.begin[a] = std::max<int64_t>(0, t.interior.begin[a] - mHalo[a]);
        t.haloed.end[a] = std::min(mDims[a], t.interior.end[a] + mHalo[a]);
    }
    return t;
}

int64_t HaloTiling::maxHaloedLength(int a) const {
    return axisSums(mDims[a], mHalo[a], mTileSize[a]).maxHaloed;
}

int64_t haloTileBytes(const Dims& size, const Dims& haloedLength, int64_t bytesPerValue) {
    const int64_t tx = size[0], ty = size[1];
    return bytesPerValue * (tx * ty * haloedLength[2] + tx * haloedLength[1] + tx * ty);
}

HaloTiling chooseHaloTiling(const Dims& dims, const Dims& halo, const SeparableCost& cost,
                            int64_t budgetBytes) {
    Dims best{64, 8, 8};
    if (voxelCount(dims) == 0) return HaloTiling(dims, halo, best);
    double bestCost = std::numeric_limits<double>::infinity();
    for (int64_t tx : candidates(dims[0], 64, 64)) {
        const AxisSums sx = axisSums(dims[0], halo[0], tx);
        for (int64_t ty : candidates(dims[1], 8, 1)) {
            const AxisSums sy = axisSums(dims[1], halo[1], ty);
            for (int64_t tz : candidates(dims[2], 8, 1)) {
                const AxisSums sz = axisSums(dims[2], halo[2], tz);
                const Dims size{tx, std::min(ty, dims[1]), std::min(tz, dims[2])};
                if (haloTileBytes(size, {sx.maxHaloed, sy.maxHaloed, sz.maxHaloed},
                                  cost.bytesPerValue) > budgetBytes)
                    continue;
                // The x pass also reads the haloed x words of every haloed row.
                const double work = cost.x * sx.interior * sy.haloed * sz.haloed +
                                    cost.y * sx.interior * sy.interior * sz.haloed +
                                    cost.z * sx.interior * sy.interior * sz.interior +
                                    (sx.haloed / 64) * sy.haloed * sz.haloed +
                                    kPerTileCost * double(sx.tiles * sy.tiles * sz.tiles);
                if (work < bestCost) {
                    bestCost = work;
                    best = size;
                }
            }
        }
    }
    return HaloTiling(dims, halo, best, bestCost);
}

bool boxHasAny(const Mask& mask, const VoxelBox& box, bool complement) {
    if (box.empty()) return false;
    const int64_t w0 = box.begin[0] >> 6, w1 = (box.end[0] - 1) >> 6;
    std::vector<uint64_t> range(size_t(w1 - w0 + 1));
    for (int64_t w = w0; w <= w1; ++w)
        range[size_t(w - w0)] = wordRangeMask(w, box.begin[0], box.end[0]);
    for (int64_t z = box.begin[2]; z < box.end[2]; ++z)
        for (int64_t y = box.begin[1]; y < box.end[1]; ++y) {
            const uint64_t* row = mask.row(y, z);
            uint64_t any = 0;
            if (complement)
                for (int64_t w = w0; w <= w1; ++w) any |= ~row[w] & range[size_t(w - w0)];
            else
                for (int64_t w = w0; w <= w1; ++w) any |= row[w] & range[size_t(w - w0)];
            if (any) return true;
        }
    return false;
}

void setBox(Mask& mask, const VoxelBox& box) {
    if (box.empty()) return;
    const int64_t w0 = box.begin[0] >> 6, w1 = (box.end[0] - 1) >> 6;
    for (int64_t z = box.begin[2]; z < box.end[2]; ++z)
        for (int64_t y = box.begin[1]; y < box.end[1]; ++y) {
            uint64_t* row = mask.row(y, z);
            for (int64_t w = w0; w <= w1; ++w) row[w] |= wordRangeMask(w, box.begin[0], box.end[0]);
        }
}

}  // namespace cryoatlas::segment
