#include "segment/fill_holes.h"

#include <algorithm>
#include <atomic>
#include <string>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/component_runs.h"
#include "segment/hole_runs.h"

namespace cryoatlas::segment {

namespace {

constexpr int64_t kRowGrain = 1024;

// True when some bit of [x0, x1) of `row` is clear (a voxel of the run lies outside the region).
inline bool anyClear(const uint64_t* row, int64_t x0, int64_t x1) {
    const int64_t w0 = x0 >> 6, w1 = (x1 - 1) >> 6;
    for (int64_t w = w0; w <= w1; ++w) {
        uint64_t bits = ~uint64_t(0);
        if (w == w0) bits &= ~uint64_t(0) << (x0 & 63);
        if (w == w1) bits &= ~uint64_t(0) >> (63 - ((x1 - 1) & 63));
        if (~row[w] & bits) return true;
    }
    return false;
}

// The fill on one mask: the z faces count as border when `zBorder` (3-D), not otherwise (a single
// slice of dims (nu, nv, 1) filled in 2-D).
Mask fillCore(const Mask& mask, Connectivity background, const Mask* region, bool zBorder,
              bool threaded) {
    if (mask.empty()) return mask;
    const ComponentRuns t = labelComponentRuns(complementOf(mask, threaded), background, threaded);
    std::vector<uint8_t> open(size_t(t.count) + 1, 0);
    markOpenComponents(t, region, zBorder, zBorder, open, threaded);
    Mask out = mask;
    paintRuns(t, out, [&](uint32_t label) { return open[label] == 0; }, threaded);
    return out;
}

// Transposes a 64x64 bit matrix in place: bit j of a[i] becomes bit i of a[j]. Recursive block
// swaps (Hacker's Delight 7-3) for the least-significant-bit-first convention.
void transpose64(uint64_t* a) {
    uint64_t m = 0x00000000FFFFFFFFull;
    for (int j = 32; j != 0; j >>= 1, m ^= m << j) {
        for (int k = 0; k < 64; k = ((k | j) + 1) & ~j) {
            const uint64_t t = ((a[k] >> j) ^ a[k | j]) & m;
            a[k] ^= t << j;
            a[k | j] ^= t;
        }
    }
}

// The volume rearranged so that the slices normal to `axis` are its z slices, with the in-plane
// axes (u, v) of slice_plane.h: axis 1 gives T(x, z, y) = M(x, y, z) (a row permutation), axis 0
// gives T(y, z, x) = M(x, y, z) (64x64 bit transposes of each z slice). With `back`, src is T
// and dst, of the original dims, receives M.
void rearrange(const Mask& src, Mask& dst, int axis, bool back, bool threaded) {
    const Mask& full = back ? dst : src;  // the mask in original (x, y, z) order
    const int64_t nx = full.dim(0), ny = full.dim(1), nz = full.dim(2);
    if (axis == 1) {
        const int64_t words = full.wordsPerRow();
        parallelFor(
            0, nz, 1,
            [&](int64_t z) {
                for (int64_t y = 0; y < ny; ++y) {
                    const uint64_t* s = back ? src.row(z, y) : src.row(y, z);
                    uint64_t* d = back ? dst.row(y, z) : dst.row(z, y);
                    std::copy(s, s + words, d);
                }
            },
            threaded);
        return;
    }
    // axis 0: for each z slice, 64x64 blocks of (x, y); the transposed block's word i is the
    // column x = 64 xw + i over y = 64 yw ..., which is word yw of row (v = z, w = x) of T.
    const int64_t xWords = (nx + 63) / 64, yWords = (ny + 63) / 64;
    parallelFor(
        0, nz, 1,
        [&](int64_t z) {
            uint64_t block[64];
            for (int64_t xw = 0; xw < xWords; ++xw)
                for (int64_t yw = 0; yw < yWords; ++yw) {
                    const int64_t xn = std::min<int64_t>(64, nx - 64 * xw);
                    const int64_t yn = std::min<int64_t>(64, ny - 64 * yw);
                    if (!back) {
                        for (int64_t j = 0; j < 64; ++j)
                            block[j] = j < yn ? src.row(64 * yw + j, z)[xw] : 0;
                        transpose64(block);
                        for (int64_t i = 0; i < xn; ++i) dst.row(z, 64 * xw + i)[yw] = block[i];
                    } else {
                        for (int64_t i = 0; i < 64; ++i)
                            block[i] = i < xn ? src.row(z, 64 * xw + i)[yw] : 0;
                        transpose64(block);
                        for (int64_t j = 0; j < yn; ++j) dst.row(64 * yw + j, z)[xw] = block[j];
                    }
                }
        },
        threaded);
}

Dims rearrangedDims(const Dims& d, int axis) {
    if (axis == 0) return {d[1], d[2], d[0]};
    if (axis == 1) return {d[0], d[2], d[1]};
    return d;
}

// 2-D fill of every z slice of `mask`, each labelled on its own (so threads work on slices).
Mask fillZSlices(const Mask& mask, Connectivity background, const Mask* region, bool threaded) {
    Mask out(mask.dims(), mask.geometry());
    const int64_t nx = mask.dim(0), ny = mask.dim(1), sliceWords = mask.wordsPerRow() * ny;
    parallelFor(
        0, mask.dim(2), 1,
        [&](int64_t z) {
            Mask slice({nx, ny, 1});
            std::copy(mask.row(0, z), mask.row(0, z) + sliceWords, slice.words());
            Mask regionSlice;
            if (region) {
                regionSlice = Mask({nx, ny, 1});
                std::copy(region->row(0, z), region->row(0, z) + sliceWords, regionSlice.words());
            }
            const Mask filled =
                fillCore(slice, background, region ? &regionSlice : nullptr, false, false);
            std::copy(filled.words(), filled.words() + sliceWords, out.row(0, z));
        },
        threaded);
    return out;
}

}  // namespace

void checkRegion(const Mask& mask, const Mask* region, const char* what) {
    if (region && region->dims() != mask.dims())
        throw InputError(std::string(what) + ": region of dims " + formatDims(region->dims()) +
                         " does not match the mask's dims " + formatDims(mask.dims()) +
                         " (valid: a region of the same dims, or none)");
}

Mask complementOf(const Mask& mask, bool threaded) {
    Mask out(mask.dims(), mask.geometry());
    const int64_t words = mask.wordsPerRow();
    const uint64_t last = mask.lastWordMask();
    parallelChunks(
        0, mask.rowCount(), kRowGrain,
        [&](int64_t r0, int64_t r1) {
            for (int64_t r = r0; r < r1; ++r) {
                const uint64_t* src = mask.words() + r * words;
                uint64_t* dst = out.words() + r * words;
                for (int64_t i = 0; i < words; ++i) dst[i] = ~src[i];
                dst[words - 1] &= last;
            }
        },
        threaded);
    return out;
}

void markOpenComponents(const ComponentRuns& t, const Mask* region, bool firstZBorder,
                        bool lastZBorder, std::vector<uint8_t>& open, bool threaded) {
    const int64_t nx = t.dims[0], ny = t.dims[1], nz = t.dims[2];
    // open[id]: component id reaches the border or leaves the region, so it is no hole. Stores
    // are idempotent (0 -> 1), so concurrent marking gives the same flags in any order.
    parallelChunks(
        0, ny * nz, kRowGrain,
        [&](int64_t r0, int64_t r1) {
            for (int64_t r = r0; r < r1; ++r) {
                const int64_t y = r % ny, z = r / ny;
                const bool borderRow = y == 0 || y == ny - 1 || (firstZBorder && z == 0) ||
                                       (lastZBorder && z == nz - 1);
                const uint64_t* regionRow = region ? region->row(y, z) : nullptr;
                for (int64_t i = t.rowStart[size_t(r)]; i < t.rowStart[size_t(r + 1)]; ++i) {
                    const ComponentRun& run = t.runs[size_t(i)];
                    std::atomic_ref<uint8_t> flag(open[run.label]);
                    if (flag.load(std::memory_order_relaxed)) continue;
                    if (borderRow || run.x0 == 0 || int64_t(run.x1) == nx ||
                        (regionRow && anyClear(regionRow, run.x0, run.x1)))
                        flag.store(1, std::memory_order_relaxed);
                }
            }
        },
        threaded);
}

Mask fillHoles(const Mask& mask, Connectivity background, const Mask* region, bool threaded) {
    checkRegion(mask, region, "fill holes");
    return fillCore(mask, background, region, true, threaded);
}

Mask fillHolesPerSlice(const Mask& mask, int axis, Connectivity background, const Mask* region,
                       bool threaded) {
    if (axis < 0 || axis > 2)
        throw InputError("fill holes per slice: axis " + std::to_string(axis) +
                         " is not valid; valid: 0 (x), 1 (y), 2 (z)");
    checkRegion(mask, region, "fill holes per slice");
    if (mask.empty()) return mask;
    if (axis == 2) return fillZSlices(mask, background, region, threaded);
    const Dims td = rearrangedDims(mask.dims(), axis);
    Mask t(td), tRegion;
    rearrange(mask, t, axis, false, threaded);
    if (region) {
        tRegion = Mask(td);
        rearrange(*region, tRegion, axis, false, threaded);
    }
    const Mask filled = fillZSlices(t, background, region ? &tRegion : nullptr, threaded);
    Mask out(mask.dims(), mask.geometry());
    rearrange(filled, out, axis, true, threaded);
    return out;
}

}  // namespace cryoatlas::segment
