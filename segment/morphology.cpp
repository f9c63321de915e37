#include "segment/morphology.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"

namespace cryoatlas::segment {

namespace {

// Offsets (dy, dz) that share one x half width: their rows are ORed, then dilated along x once.
struct RowGroup {
    int64_t halfWidth = 0;
    std::vector<std::array<int64_t, 2>> offsets;
};

std::vector<RowGroup> groupByHalfWidth(const ElementRuns& element) {
    std::vector<RowGroup> groups;
    for (const ElementRun& run : element.runs) {
        auto it = std::find_if(groups.begin(), groups.end(),
                               [&](const RowGroup& g) { return g.halfWidth == run.halfWidth; });
        if (it == groups.end()) {
            groups.push_back({run.halfWidth, {}});
            it = groups.end() - 1;
        }
        it->offsets.push_back({run.dy, run.dz});
    }
    std::sort(groups.begin(), groups.end(),
              [](const RowGroup& a, const RowGroup& b) { return a.halfWidth < b.halfWidth; });
    return groups;
}

// t[x] |= t[x + k] (bits past the row are zero). Ascending order reads only unmodified words.
inline void spreadDown(uint64_t* t, int64_t words, int64_t k) {
    const int64_t q = k >> 6;
    const int b = int(k & 63);
    if (q >= words) return;
    if (b == 0) {
        for (int64_t i = 0; i + q < words; ++i) t[i] |= t[i + q];
        return;
    }
    for (int64_t i = 0; i + q < words; ++i) {
        uint64_t v = t[i + q] >> b;
        if (i + q + 1 < words) v |= t[i + q + 1] << (64 - b);
        t[i] |= v;
    }
}

// t[x] |= t[x - k] (bits before x = 0 are zero). Descending order reads only unmodified words.
inline void spreadUp(uint64_t* t, int64_t words, int64_t k) {
    const int64_t q = k >> 6;
    const int b = int(k & 63);
    if (q >= words) return;
    for (int64_t i = words - 1; i >= q; --i) {
        uint64_t v = t[i - q] << b;
        if (b && i - q - 1 >= 0) v |= t[i - q - 1] >> (64 - b);
        t[i] |= v;
    }
}

// In-place dilation of one row along x by [-h, h], by doubling: [0, h] then [-h, 0]. Bits spread
// into the padding; the caller masks them off.
void dilateRowX(uint64_t* t, int64_t words, int64_t h) {
    int64_t span = 1;  // t[x] covers offsets [0, span - 1]
    while (2 * span <= h + 1) {
        spreadDown(t, words, span);
        span *= 2;
    }
    if (span < h + 1) spreadDown(t, words, h + 1 - span);
    span = 1;
    while (2 * span <= h + 1) {
        spreadUp(t, words, span);
        span *= 2;
    }
    if (span < h + 1) spreadUp(t, words, h + 1 - span);
}

// acc |= t dilated along x by [-1, 1] over `words` consecutive words: one pass, with carries
// between neighbouring words. Over a block of several rows a carry also crosses from one row's
// last word to the next row's first; that is harmless when dims.x % 64 != 0 (the top bit of a
// row's last word is zero padding, and the bit carried into it is masked off later), so callers
// pass whole slices then and single rows otherwise.
inline void orDilatedByOne(uint64_t* __restrict acc, const uint64_t* __restrict t, int64_t words) {
    if (words == 1) {
        acc[0] |= t[0] | (t[0] << 1) | (t[0] >> 1);
        return;
    }
    acc[0] |= t[0] | (t[0] << 1) | (t[0] >> 1) | (t[1] << 63);
    // Independent words (no carried variable), so the compiler vectorises this loop.
    for (int64_t i = 1; i + 1 < words; ++i)
        acc[i] |= t[i] | (t[i] << 1) | (t[i - 1] >> 63) | (t[i] >> 1) | (t[i + 1] << 63);
    const int64_t l = words - 1;
    acc[l] |= t[l] | (t[l] << 1) | (t[l] >> 1) | (t[l - 1] >> 63);
}

// dst (= or |=) the OR of K source blocks (Invert: the OR of their complements, as
// ~(s0 & s1 & ...)); one pass that reads each source once and writes dst once, vectorised.
template <bool Invert, bool Accumulate, int K>
inline void combinePass(uint64_t* __restrict dst, const uint64_t* const* s, int64_t n) {
    const uint64_t* __restrict s0 = s[0];
    const uint64_t* __restrict s1 = s[K > 1 ? 1 : 0];
    const uint64_t* __restrict s2 = s[K > 2 ? 2 : 0];
    const uint64_t* __restrict s3 = s[K > 3 ? 3 : 0];
    for (int64_t i = 0; i < n; ++i) {
        uint64_t v;
        if constexpr (Invert) {
            v = s0[i];
            if constexpr (K > 1) v &= s1[i];
            if constexpr (K > 2) v &= s2[i];
            if constexpr (K > 3) v &= s3[i];
            v = ~v;
        } else {
            v = s0[i];
            if constexpr (K > 1) v |= s1[i];
            if constexpr (K > 2) v |= s2[i];
            if constexpr (K > 3) v |= s3[i];
        }
        if constexpr (Accumulate)
            dst[i] |= v;
        else
            dst[i] = v;
    }
}

template <bool Invert, bool Accumulate>
void combineUpToFour(uint64_t* dst, const uint64_t* const* s, int k, int64_t n) {
    if (k == 1)
        combinePass<Invert, Accumulate, 1>(dst, s, n);
    else if (k == 2)
        combinePass<Invert, Accumulate, 2>(dst, s, n);
    else if (k == 3)
        combinePass<Invert, Accumulate, 3>(dst, s, n);
    else
        combinePass<Invert, Accumulate, 4>(dst, s, n);
}

// dst (= or |=) the OR of `count` source blocks of n words (complements for Invert), four
// sources per pass; with no sources, dst is zeroed (or left alone when accumulating).
template <bool Invert>
void combineBlocks(uint64_t* dst, const uint64_t* const* s, int count, int64_t n, bool accumulate) {
    if (count == 0 && !accumulate) std::fill(dst, dst + n, uint64_t(0));
    for (int j = 0; j < count; j += 4, accumulate = true) {
        if (accumulate)
            combineUpToFour<Invert, true>(dst, s + j, std::min(4, count - j), n);
        else
            combineUpToFour<Invert, false>(dst, s + j, std::min(4, count - j), n);
    }
}

inline void orBlock(uint64_t* __restrict acc, const uint64_t* __restrict src, int64_t n) {
    for (int64_t i = 0; i < n; ++i) acc[i] |= src[i];
}

// Dilation of src (Invert = false), or erosion as complement(dilate(complement(src))) (Invert =
// true), one output slice at a time into dst, which must be all zero. For an offset (dy, dz) the
// source rows of a run of output rows form one contiguous block shifted by dy rows, so a group's
// offsets are combined in long passes over the slice: the rows whose every offset stays inside
// in y form one block, and the few rows near y = 0 and y = ny - 1 are done row by row with the
// offsets that remain. Offsets leaving the volume contribute nothing either way.
template <bool Invert>
void morphSlices(const Mask& src, Mask& dst, const std::vector<RowGroup>& groups, bool threaded) {
    const int64_t words = src.wordsPerRow(), ny = src.dim(1), nz = src.dim(2);
    const int64_t sliceWords = words * ny;
    const uint64_t lastMask = src.lastWordMask();
    const bool fullLastWord = (src.dim(0) & 63) == 0;
    parallelChunks(
        0, nz, 1,
        [&](int64_t z0, int64_t z1) {
            std::vector<uint64_t> tmpStore(static_cast<size_t>(sliceWords));
            std::vector<const uint64_t*> streams;
            uint64_t* tmp = tmpStore.data();
            for (int64_t z = z0; z < z1; ++z) {
                uint64_t* acc = dst.row(0, z);
                for (const RowGroup& g : groups) {
                    const bool intoAcc = g.halfWidth == 0;
                    if (!Invert && g.halfWidth == 1 && !fullLastWord && g.offsets.size() == 1 &&
                        g.offsets[0][0] == 0) {
                        // One whole source slice (the centre row of face6 and small balls): dilate
                        // it along x straight from the source, without a copy.
                        const int64_t zz = z + g.offsets[0][1];
                        if (zz >= 0 && zz < nz) orDilatedByOne(acc, src.row(0, zz), sliceWords);
                        continue;
                    }
                    uint64_t* target = intoAcc ? acc : tmp;
                    int64_t reach = 0;  // largest |dy| of the group
                    for (const auto& o : g.offsets) reach = std::max(reach, std::abs(o[0]));
                    // Rows [ya, yb) with every offset inside in y, then the rows around them.
                    const int64_t ya = std::min(reach, ny), yb = std::max(ya, ny - reach);
                    auto combineRows = [&](int64_t y0, int64_t y1, bool interior) {
                        streams.clear();
                        for (const auto& o : g.offsets) {
                            const int64_t yy = y0 + o[0], zz = z + o[1];
                            if (zz < 0 || zz >= nz) continue;
                            if (!interior && (yy < 0 || yy >= ny)) continue;
                            streams.push_back(src.row(yy, zz));
                        }
                        combineBlocks<Invert>(target + y0 * words, streams.data(),
                                              int(streams.size()), (y1 - y0) * words, intoAcc);
                    };
                    if (ya < yb) combineRows(ya, yb, true);
                    for (int64_t y = 0; y < ny; ++y) {
                        if (y == ya && ya < yb) y = yb;
                        if (y >= ny) break;
                        combineRows(y, y + 1, false);
                    }
                    if (intoAcc) continue;
                    if constexpr (Invert)  // complemented padding must not spread into the row
                        if (!fullLastWord)
                            for (int64_t y = 0; y < ny; ++y) tmp[y * words + words - 1] &= lastMask;
                    if (g.halfWidth == 1 && !fullLastWord) {
                        orDilatedByOne(acc, tmp, sliceWords);
                    } else if (g.halfWidth == 1) {
                        for (int64_t y = 0; y < ny; ++y)
                            orDilatedByOne(acc + y * words, tmp + y * words, words);
                    } else {
                        for (int64_t y = 0; y < ny; ++y)
                            dilateRowX(tmp + y * words, words, g.halfWidth);
                        orBlock(acc, tmp, sliceWords);
                    }
                }
                if constexpr (Invert)
                    for (int64_t i = 0; i < sliceWords; ++i) acc[i] = ~acc[i];
                for (int64_t y = 0; y < ny; ++y) acc[y * words + words - 1] &= lastMask;
            }
        },
        threaded);
}

// From this radius on, a 6-, 18- or 26-element of integer radius r in voxels is applied as r
// passes of its unit element (identical by definition, also at the border), which costs O(r)
// passes instead of one pass with O(r^2) rows per output row.
constexpr double kIterateFromRadius = 4;
// Beyond this many x-runs (a ball of radius about 200 voxels) an element is almost surely a unit
// mistake, and a single operation would take many minutes.
constexpr size_t kMaxElementRuns = size_t(1) << 17;

template <bool Invert>
Mask morph(const Mask& mask, const StructuringElement& element, bool threaded) {
    const double r = element.radius;
    if (element.shape != ElementShape::Ball && element.unit == RadiusUnit::Voxels &&
        r >= kIterateFromRadius && std::isfinite(r) && r == std::floor(r)) {
        // After sum(dims - 1) passes the element covers every offset inside the volume.
        const int64_t saturate = std::max<int64_t>(0, mask.dim(0) - 1) +
                                 std::max<int64_t>(0, mask.dim(1) - 1) +
                                 std::max<int64_t>(0, mask.dim(2) - 1);
        const int64_t passes = std::min<int64_t>(int64_t(r), std::max<int64_t>(saturate, 1));
        const StructuringElement unit{element.shape, 1.0, RadiusUnit::Voxels};
        Mask out = morph<Invert>(mask, unit, threaded);
        for (int64_t i = 1; i < passes; ++i) out = morph<Invert>(out, unit, threaded);
        return out;
    }
    const int64_t clip[3] = {std::max<int64_t>(0, mask.dim(0) - 1),
                             std::max<int64_t>(0, mask.dim(1) - 1),
                             std::max<int64_t>(0, mask.dim(2) - 1)};
    // Resolve (and so validate) the element even for an empty mask.
    const ElementRuns runs = resolveElement(element, mask.geometry().spacing, clip);
    if (runs.runs.size() > kMaxElementRuns)
        throw InputError("structuring element " + describe(element) + " has " +
                         std::to_string(runs.runs.size()) + " x-runs in this volume, more than " +
                         "the " + std::to_string(kMaxElementRuns) +
                         " supported; use a smaller "
                         "radius (a ball of radius up to about 200 voxels)");
    if (mask.empty() || (runs.runs.size() == 1 && runs.runs[0].halfWidth == 0)) return mask;
    Mask out(mask.dims(), mask.geometry());
    morphSlices<Invert>(mask, out, groupByHalfWidth(runs), threaded);
    return out;
}

}  // namespace

std::string morphologyOpName(MorphologyOp op) {
    switch (op) {
        case MorphologyOp::Erode:
            return "erode";
        case MorphologyOp::Dilate:
            return "dilate";
        case MorphologyOp::Open:
            return "open";
        case MorphologyOp::Close:
            return "close";
    }
    return "unknown";
}

MorphologyOp morphologyOpFromName(const std::string& name) {
    for (MorphologyOp op :
         {MorphologyOp::Erode, MorphologyOp::Dilate, MorphologyOp::Open, MorphologyOp::Close})
        if (name == morphologyOpName(op)) return op;
    throw InputError("morphology operation '" + name +
                     "' is unknown; valid: erode, dilate, open, close");
}

Mask dilateMask(const Mask& mask, const StructuringElement& element, bool threaded) {
    return morph<false>(mask, element, threaded);
}

Mask erodeMask(const Mask& mask, const StructuringElement& element, bool threaded) {
    return morph<true>(mask, element, threaded);
}

Mask openMask(const Mask& mask, const StructuringElement& element, bool threaded) {
    return dilateMask(erodeMask(mask, element, threaded), element, threaded);
}

Mask closeMask(const Mask& mask, const StructuringElement& element, bool threaded) {
    return erodeMask(dilateMask(mask, element, threaded), element, threaded);
}

Mask applyMorphology(const Mask& mask, MorphologyOp op, const StructuringElement& element,
                     bool threaded) {
    switch (op) {
        case MorphologyOp::Erode:
            return erodeMask(mask, element, threaded);
        case MorphologyOp::Dilate:
            return dilateMask(mask, element, threaded);
        case MorphologyOp::Open:
            return openMask(mask, element, threaded);
        case MorphologyOp::Close:
            return closeMask(mask, element, threaded);
    }
    throw UsageError("morphology operation " + std::to_string(int(op)) +
                     " is not one of erode, dilate, open, close");
}

}  // namespace cryoatlas::segment
