#include "segment/slice_interpolation.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/slice_plane.h"

namespace cryoatlas::segment {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int32_t kNoSite = std::numeric_limits<int32_t>::max();

// An inclusive (u, v) box of a slice; empty when u1 < u0.
struct Box {
    int64_t u0 = 0, u1 = -1, v0 = 0, v1 = -1;
    bool empty() const { return u1 < u0 || v1 < v0; }
    int64_t width() const { return u1 - u0 + 1; }
    int64_t height() const { return v1 - v0 + 1; }
    Box hull(const Box& o) const {
        if (empty()) return o;
        if (o.empty()) return *this;
        return {std::min(u0, o.u0), std::max(u1, o.u1), std::min(v0, o.v0), std::max(v1, o.v1)};
    }
};

Box boundingBox(const Mask& slice) {
    Box b;
    for (int64_t v = 0; v < slice.dim(1); ++v) {
        const uint64_t* row = slice.row(v, 0);
        for (int64_t w = 0; w < slice.wordsPerRow(); ++w) {
            if (!row[w]) continue;
            const int64_t lo = 64 * w + std::countr_zero(row[w]);
            const int64_t hi = 64 * w + 63 - std::countl_zero(row[w]);
            if (b.empty()) b = {lo, hi, v, v};
            b.u0 = std::min(b.u0, lo);
            b.u1 = std::max(b.u1, hi);
            b.v1 = v;
        }
    }
    return b;
}

// Felzenszwalb-Huttenlocher: d[q] = min_r (q s - r s)^2 + f[r] over the finite f (the lower
// envelope of parabolas rooted at r s), in O(n). v and z are scratch of n entries.
void lowerEnvelope(const double* f, int64_t n, double s, double* d, int64_t* v, double* z) {
    int64_t m = 0;
    for (int64_t q = 0; q < n; ++q) {
        if (f[q] == kInf) continue;
        const double pq = double(q) * s, fq = f[q] + pq * pq;
        double boundary = -kInf;
        while (m > 0) {
            const double pr = double(v[m - 1]) * s;
            boundary = (fq - (f[v[m - 1]] + pr * pr)) / (2.0 * (pq - pr));
            if (boundary > z[m - 1]) break;
            --m;  // parabola v[m-1] is nowhere the lowest
        }
        if (m == 0) boundary = -kInf;
        v[m] = q;
        z[m] = boundary;
        ++m;
    }
    if (m == 0) {
        std::fill(d, d + n, kInf);
        return;
    }
    int64_t j = 0;
    for (int64_t q = 0; q < n; ++q) {
        const double p = double(q) * s;
        while (j + 1 < m && z[j + 1] < p) ++j;
        const double e = p - double(v[j]) * s;
        d[q] = e * e + f[v[j]];
    }
}

// The signed distance map (mm) of one key slice over `region` (u fastest within the region).
// Exact on the region because it holds the shape's bounding box grown by one voxel: every set
// voxel lies in it, and the nearest unset voxel of a set voxel does too (clamping an unset voxel
// outside the region onto the region's border gives a closer voxel, also unset). Every set voxel
// is >= half the smaller spacing and every unset voxel <= minus that, so the sign is the slice.
std::vector<float> signedDistance(const Mask& slice, const Box& region, double su, double sv) {
    const int64_t w = region.width(), h = region.height();
    auto bit = [&](int64_t u, int64_t v) {
        const int64_t x = u + region.u0;
        return bool((slice.row(v + region.v0, 0)[x >> 6] >> (x & 63)) & 1u);
    };
    // Pass 1, along v for all u at once (row by row, so the writes are contiguous): the index
    // distance to the nearest set (toSet) and unset (toUnset) voxel in the same column.
    std::vector<int32_t> toSet(size_t(w * h)), toUnset(size_t(w * h));
    std::vector<int32_t> lastSet(size_t(w), -1), lastUnset(size_t(w), -1);
    for (int64_t v = 0; v < h; ++v)
        for (int64_t u = 0; u < w; ++u) {
            (bit(u, v) ? lastSet : lastUnset)[size_t(u)] = int32_t(v);
            const size_t i = size_t(u + w * v);
            toSet[i] = lastSet[size_t(u)] < 0 ? kNoSite : int32_t(v) - lastSet[size_t(u)];
            toUnset[i] = lastUnset[size_t(u)] < 0 ? kNoSite : int32_t(v) - lastUnset[size_t(u)];
        }
    std::fill(lastSet.begin(), lastSet.end(), -1);
    std::fill(lastUnset.begin(), lastUnset.end(), -1);
    for (int64_t v = h - 1; v >= 0; --v)
        for (int64_t u = 0; u < w; ++u) {
            (bit(u, v) ? lastSet : lastUnset)[size_t(u)] = int32_t(v);
            const size_t i = size_t(u + w * v);
            if (lastSet[size_t(u)] >= 0)
                toSet[i] = std::min(toSet[i], lastSet[size_t(u)] - int32_t(v));
            if (lastUnset[size_t(u)] >= 0)
                toUnset[i] = std::min(toUnset[i], lastUnset[size_t(u)] - int32_t(v));
        }
    // Pass 2, along u on each row: the lower envelope of the columns' squared mm distances.
    const double half = 0.5 * std::min(su, sv);
    // No unset (or set) voxel at all: the slice's diagonal stands in for the infinite distance.
    const double cap = std::hypot(double(slice.dim(0)) * su, double(slice.dim(1)) * sv);
    std::vector<float> out(size_t(w * h));
    const size_t n = static_cast<size_t>(w);
    std::vector<double> fSet(n), fUnset(n), dSet(n), dUnset(n), z(n);
    std::vector<int64_t> hull(n);
    auto squared = [&](int32_t c) {
        return c == kNoSite ? kInf : (double(c) * sv) * (double(c) * sv);
    };
    for (int64_t v = 0; v < h; ++v) {
        for (int64_t u = 0; u < w; ++u) {
            fSet[size_t(u)] = squared(toSet[size_t(u + w * v)]);
            fUnset[size_t(u)] = squared(toUnset[size_t(u + w * v)]);
        }
        lowerEnvelope(fSet.data(), w, su, dSet.data(), hull.data(), z.data());
        lowerEnvelope(fUnset.data(), w, su, dUnset.data(), hull.data(), z.data());
        for (int64_t u = 0; u < w; ++u) {
            const bool in = toSet[size_t(u + w * v)] == 0;
            const double d2 = in ? dUnset[size_t(u)] : dSet[size_t(u)];
            const double d = (d2 == kInf ? cap : std::sqrt(d2)) - half;
            out[size_t(u + w * v)] = float(in ? d : -d);
        }
    }
    return out;
}

// One key slice: where its shape is, the region its map covers, and the map.
struct KeyMap {
    Box shape;   // bounding box of the set voxels
    Box region;  // the map's extent
    std::vector<float> map;
    const float* at(int64_t u, int64_t v) const {
        return map.data() + (u - region.u0) + region.width() * (v - region.v0);
    }
};

// ORs into `row` bit u for u0 <= u < u1 where w0 a[u] + w1 b[u] > 0 (a and b point at u0).
void interpolateSpan(const float* a, const float* b, float w0, float w1, int64_t u0, int64_t u1,
                     uint64_t* row) {
    for (int64_t u = u0; u < u1;) {
        const int64_t end = std::min(u1, (u | 63) + 1);
        uint64_t bits = 0;
        for (; u < end; ++u, ++a, ++b) bits |= uint64_t(w0 * *a + w1 * *b > 0.0f) << (u & 63);
        row[(end - 1) >> 6] |= bits;
    }
}

// The slices along `axis` that hold any voxel, in increasing order.
std::vector<int64_t> findKeySlices(const Mask& keys, int axis) {
    const int64_t ny = keys.dim(1), nz = keys.dim(2), wpr = keys.wordsPerRow();
    std::vector<int64_t> out;
    if (axis == 0) {
        std::vector<uint64_t> any(size_t(wpr), 0);
        for (int64_t r = 0; r < ny * nz; ++r) {
            const uint64_t* row = keys.words() + r * wpr;
            for (int64_t w = 0; w < wpr; ++w) any[size_t(w)] |= row[w];
        }
        for (int64_t x = 0; x < keys.dim(0); ++x)
            if ((any[size_t(x >> 6)] >> (x & 63)) & 1u) out.push_back(x);
        return out;
    }
    for (int64_t k = 0; k < keys.dim(axis); ++k) {
        bool found = false;
        for (int64_t j = 0; j < (axis == 1 ? nz : ny) && !found; ++j) {
            const uint64_t* row = axis == 1 ? keys.row(k, j) : keys.row(j, k);
            found = std::any_of(row, row + wpr, [](uint64_t w) { return w != 0; });
        }
        if (found) out.push_back(k);
    }
    return out;
}

// One slice between two keys: keys `key` and `key + 1` (indices into the key list) blended with
// weights w0 = 1 - t and w1 = t, over `box`.
struct Gap {
    int64_t slice = 0;
    size_t key = 0;
    float w0 = 1.0f, w1 = 0.0f;
    Box box;
};

}  // namespace

Mask interpolateSlices(const Mask& keys, int axis, bool threaded) {
    if (axis < 0 || axis > 2)
        throw InputError("interpolateSlices: axis " + std::to_string(axis) +
                         " is not valid; valid: 0 (x), 1 (y), 2 (z)");
    const std::array<int, 2> plane = planeAxes(axis);
    const double su = keys.geometry().spacing[plane[0]], sv = keys.geometry().spacing[plane[1]];
    for (const double s : {su, sv})
        if (!std::isfinite(s) || s <= 0.0)
            throw InputError("interpolateSlices: the in-plane spacing of the " + axisName(axis) +
                             " slices must be finite and > 0 mm, got " + std::to_string(s));

    if (keys.empty()) return keys;
    const std::vector<int64_t> keyList = findKeySlices(keys, axis);
    if (keyList.size() < 2) return keys;

    // The key slices are the only non-empty slices of `keys`, so the result starts as a copy and
    // the slices between keys are added. Only keys next to a gap need a map; each covers the hull
    // of its own shape and those of its neighbours across a gap (where the blends that use it
    // can be positive), grown by one voxel: see signedDistance.
    Mask out = keys;
    const int64_t nu = keys.dim(plane[0]), nv = keys.dim(plane[1]);
    const int64_t keyCount = int64_t(keyList.size());
    auto gapBefore = [&](int64_t j) {
        return j > 0 && keyList[size_t(j)] - keyList[size_t(j - 1)] > 1;
    };
    auto gapAfter = [&](int64_t j) {
        return j + 1 < keyCount && keyList[size_t(j + 1)] - keyList[size_t(j)] > 1;
    };
    std::vector<Mask> slices(keyList.size());
    std::vector<KeyMap> maps(keyList.size());
    parallelFor(
        0, keyCount, 1,
        [&](int64_t j) {
            if (!gapBefore(j) && !gapAfter(j)) return;
            slices[size_t(j)] = extractSlice(keys, {axis, keyList[size_t(j)]});
            maps[size_t(j)].shape = boundingBox(slices[size_t(j)]);
        },
        threaded);
    parallelFor(
        0, keyCount, 1,
        [&](int64_t j) {
            if (!gapBefore(j) && !gapAfter(j)) return;
            KeyMap& m = maps[size_t(j)];
            Box r = m.shape;
            if (gapBefore(j)) r = r.hull(maps[size_t(j - 1)].shape);
            if (gapAfter(j)) r = r.hull(maps[size_t(j + 1)].shape);
            m.region = {std::max<int64_t>(r.u0 - 1, 0), std::min(r.u1 + 1, nu - 1),
                        std::max<int64_t>(r.v0 - 1, 0), std::min(r.v1 + 1, nv - 1)};
            m.map = signedDistance(slices[size_t(j)], m.region, su, sv);
            slices[size_t(j)] = Mask();
        },
        threaded);

    // The slices between keys, each with the two keys to blend and its box: the hull of the two
    // shapes, outside which both maps are negative, so nothing is set there.
    std::vector<Gap> gaps;
    for (int64_t j = 0; j + 1 < keyCount; ++j)
        for (int64_t k = keyList[size_t(j)] + 1; k < keyList[size_t(j + 1)]; ++k) {
            const double t = double(k - keyList[size_t(j)]) /
                             double(keyList[size_t(j + 1)] - keyList[size_t(j)]);
            gaps.push_back({k, size_t(j), float(1.0 - t), float(t),
                            maps[size_t(j)].shape.hull(maps[size_t(j + 1)].shape)});
        }
    if (gaps.empty()) return out;
    if (axis != 0) {
        // Slices of y or z own whole rows (u = x along the row), so slices run in parallel.
        parallelFor(
            0, int64_t(gaps.size()), 1,
            [&](int64_t i) {
                const Gap& g = gaps[size_t(i)];
                const KeyMap &a = maps[g.key], &b = maps[g.key + 1];
                for (int64_t v = g.box.v0; v <= g.box.v1; ++v)
                    interpolateSpan(a.at(g.box.u0, v), b.at(g.box.u0, v), g.w0, g.w1, g.box.u0,
                                    g.box.u1 + 1,
                                    axis == 2 ? out.row(v, g.slice) : out.row(g.slice, v));
            },
            threaded);
        return out;
    }
    // x slices share every word of a row, so run over z rows instead: row (y, z) collects
    // position (u, v) = (y, z) of each slice x between keys.
    parallelFor(
        0, keys.dim(2), 1,
        [&](int64_t z) {
            for (int64_t y = 0; y < keys.dim(1); ++y) {
                uint64_t* row = out.row(y, z);
                for (const Gap& g : gaps) {
                    if (y < g.box.u0 || y > g.box.u1 || z < g.box.v0 || z > g.box.v1) continue;
                    const float value =
                        g.w0 * *maps[g.key].at(y, z) + g.w1 * *maps[g.key + 1].at(y, z);
                    if (value > 0.0f) row[g.slice >> 6] |= uint64_t(1) << (g.slice & 63);
                }
            }
        },
        threaded);
    return out;
}

}  // namespace cryoatlas::segment
