#include "segment/smoothing.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <string>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"
#include "segment/halo_tiles.h"

namespace cryoatlas::segment {

namespace {

constexpr int64_t kMaxMedianRadius = 65535;
constexpr int64_t kSliceGrain = 16;   // output z slices per chunk
constexpr int64_t kStripWords = 256;  // words per strip of the z sums and the comparison

int widthOf(int64_t maxCount) { return int(std::bit_width(uint64_t(maxCount))); }

// dst = a + b over n words, all three bit-sliced counts: plane j of x at x + j * xStride, the
// planes at or beyond an operand's width being zero; dst gets dW planes (enough for the sum) and
// may be a itself (in place, same stride). The carries of the n words live in `carry`. Each plane
// is one plain pass over the words (a full adder, a half adder, a copy), which vectorises.
void addCounts(uint64_t* dst, int64_t dS, int dW, const uint64_t* a, int64_t aS, int aW,
               const uint64_t* b, int64_t bS, int bW, int64_t n, uint64_t* carry) {
    bool carrying = false;
    for (int j = 0; j < dW; ++j) {
        uint64_t* d = dst + j * dS;
        const uint64_t* pa = j < aW ? a + j * aS : nullptr;
        const uint64_t* pb = j < bW ? b + j * bS : nullptr;
        if (pa && pb) {
            if (carrying) {
                for (int64_t i = 0; i < n; ++i) {
                    const uint64_t x = pa[i] ^ pb[i], c = carry[i];
                    carry[i] = (pa[i] & pb[i]) | (c & x);
                    d[i] = x ^ c;
                }
            } else {
                for (int64_t i = 0; i < n; ++i) {
                    const uint64_t x = pa[i], y = pb[i];
                    carry[i] = x & y;
                    d[i] = x ^ y;
                }
            }
            carrying = true;
        } else if (pa || pb) {
            const uint64_t* p = pa ? pa : pb;
            if (carrying) {
                for (int64_t i = 0; i < n; ++i) {
                    const uint64_t x = p[i], c = carry[i];
                    carry[i] = x & c;
                    d[i] = x ^ c;
                }
            } else if (d != p) {
                std::copy(p, p + n, d);
            }
        } else if (carrying) {
            std::copy(carry, carry + n, d);
            carrying = false;
        } else {
            std::fill(d, d + n, uint64_t(0));
        }
    }
}

// gt = (count > threshold) over n words, count having `width` planes at stride cS: most
// significant plane first, gt collects the words already greater and eq those still equal to
// the threshold's leading bits.
void compareCounts(const uint64_t* count, int64_t cS, int width, uint64_t threshold,
                   uint64_t* __restrict gt, uint64_t* __restrict eq, int64_t n) {
    std::fill(gt, gt + n, uint64_t(0));
    std::fill(eq, eq + n, ~uint64_t(0));
    for (int j = width - 1; j >= 0; --j) {
        const uint64_t* __restrict c = count + j * cS;
        if ((threshold >> j) & 1) {
            for (int64_t i = 0; i < n; ++i) eq[i] &= c[i];
        } else {
            for (int64_t i = 0; i < n; ++i) {
                gt[i] |= eq[i] & c[i];
                eq[i] &= ~c[i];
            }
        }
    }
}

// Sets bits [x0, x1) of a row (x1 > x0).
inline void setBits(uint64_t* row, int64_t x0, int64_t x1) {
    for (int64_t x = x0; x < x1;) {
        const int64_t w = x >> 6, b = x & 63, n = std::min<int64_t>(64 - b, x1 - x);
        row[w] |= (n == 64 ? ~uint64_t(0) : ((uint64_t(1) << n) - 1)) << b;
        x += n;
    }
}

class Median {
public:
    Median(const Mask& mask, const std::array<int64_t, 3>& r)
        : mMask(mask), mR(r), mWords(mask.wordsPerRow()), mNx(mask.dim(0)), mNy(mask.dim(1)),
          mNz(mask.dim(2)), mSliceWords(mWords * mNy) {
        mMaxX = 2 * r[0] + 1;
        mMaxY = mMaxX * (2 * r[1] + 1);
        mSize = mMaxY * (2 * r[2] + 1);
        mWidthX = widthOf(mMaxX);
        mWidthY = widthOf(mMaxY);
        mWidthZ = widthOf(mSize);
        // Bits 0 .. nx + 2 r.x of the row extended by its clamped ends, and a spare word read
        // by the last unaligned extraction.
        mExtWords = (mNx + 2 * r[0] + 63) / 64 + 1;
    }

    void run(Mask& out, bool threaded) const {
        parallelChunks(
            0, mNz, kSliceGrain, [&](int64_t z0, int64_t z1) { chunk(out, z0, z1); }, threaded);
    }

private:
    struct Scratch {
        std::vector<uint64_t> x, carry, ext, shifted, acc, eq;
    };

    // The x sums of slice z (mWidthX planes of mSliceWords) into `target`.
    void xSums(int64_t z, uint64_t* X, Scratch& s) const {
        const int64_t rx = mR[0], W = mWords, sw = mSliceWords;
        if (rx == 0) {
            std::copy(mMask.row(0, z), mMask.row(0, z) + sw, X);
            return;
        }
        if (rx == 1) {
            // Full adder of the row shifted by -1, 0, +1, the ends clamped.
            const int p = int((mNx - 1) & 63);
            for (int64_t y = 0; y < mNy; ++y) {
                const uint64_t* row = mMask.row(y, z);
                uint64_t* x0 = X + y * W;
                uint64_t* x1 = X + sw + y * W;
                for (int64_t i = 0; i < W; ++i) {
                    const uint64_t b = row[i];
                    const uint64_t a = (b << 1) | (i > 0 ? row[i - 1] >> 63 : (b & 1));
                    uint64_t c = (b >> 1) | (i + 1 < W ? row[i + 1] << 63 : 0);
                    if (i + 1 == W) c |= b & (uint64_t(1) << p);
                    const uint64_t ab = a ^ b;
                    x0[i] = ab ^ c;
                    x1[i] = (a & b) | (c & ab);
                }
            }
            return;
        }
        // Extended rows: bit p of a row's extension is voxel clamp(p - r.x).
        const int64_t E = mExtWords;
        uint64_t* ext = s.ext.data();
        std::fill(ext, ext + E * mNy, uint64_t(0));
        const int64_t q = rx >> 6;
        const int b = int(rx & 63);
        for (int64_t y = 0; y < mNy; ++y) {
            const uint64_t* row = mMask.row(y, z);
            uint64_t* e = ext + y * E;
            for (int64_t i = 0; i < W; ++i) {
                e[i + q] |= row[i] << b;
                if (b) e[i + q + 1] |= row[i] >> (64 - b);
            }
            if (row[0] & 1) setBits(e, 0, rx);
            if ((row[(mNx - 1) >> 6] >> ((mNx - 1) & 63)) & 1) setBits(e, rx + mNx, mNx + 2 * rx);
        }
        // Shift k of every row (voxel x + k - r.x); shift 0 goes straight into plane 0.
        for (int64_t k = 0; k <= 2 * rx; ++k) {
            const int64_t kq = k >> 6;
            const int kb = int(k & 63);
            uint64_t* S = k == 0 ? X : s.shifted.data();
            for (int64_t y = 0; y < mNy; ++y) {
                const uint64_t* e = ext + y * E + kq;
                uint64_t* d = S + y * W;
                if (kb == 0)
                    std::copy(e, e + W, d);
                else
                    for (int64_t i = 0; i < W; ++i) d[i] = (e[i] >> kb) | (e[i + 1] << (64 - kb));
            }
            if (k > 0)
                addCounts(X, sw, widthOf(k + 1), X, sw, widthOf(k), S, sw, 1, sw, s.carry.data());
        }
    }

    // Calls fn(y, rows, yy0, yy1) over blocks of rows y .. y + rows - 1 whose source rows for the
    // offsets d0 and d1 are yy0 .. and yy1 .., clamped to the slice: one block where no offset
    // leaves the slice, single rows elsewhere.
    template <typename Fn>
    void forRows(int64_t d0, int64_t d1, Fn&& fn) const {
        const int64_t ny = mNy, lo = std::min(d0, d1), hi = std::max(d0, d1);
        const int64_t ya = std::min(std::max<int64_t>(-lo, 0), ny);
        const int64_t yb = std::max(ya, std::min(ny, ny - hi));
        auto clampRow = [&](int64_t y) { return std::min(std::max<int64_t>(y, 0), ny - 1); };
        if (yb > ya) fn(ya, yb - ya, ya + d0, ya + d1);
        for (int64_t y = 0; y < ya; ++y) fn(y, 1, clampRow(y + d0), clampRow(y + d1));
        for (int64_t y = yb; y < ny; ++y) fn(y, 1, clampRow(y + d0), clampRow(y + d1));
    }

    // The x-y sums of slice z (mWidthY planes of mSliceWords) into Y.
    void ySums(int64_t z, uint64_t* Y, Scratch& s) const {
        const int64_t ry = mR[1], W = mWords, sw = mSliceWords;
        if (ry == 0) {
            xSums(z, Y, s);
            return;
        }
        uint64_t* X = s.x.data();
        xSums(z, X, s);
        uint64_t* carry = s.carry.data();
        const int wx = mWidthX;
        // The first two offsets straight into Y (no copy), then the others in place.
        const int w2 = widthOf(2 * mMaxX);
        forRows(-ry, 1 - ry, [&](int64_t y, int64_t rows, int64_t y0, int64_t y1) {
            addCounts(Y + y * W, sw, w2, X + y0 * W, sw, wx, X + y1 * W, sw, wx, rows * W, carry);
        });
        for (int64_t dy = 2 - ry; dy <= ry; ++dy) {
            const int64_t m = dy + ry;  // addends already in Y
            const int wOld = widthOf(m * mMaxX), wNew = widthOf((m + 1) * mMaxX);
            forRows(dy, dy, [&](int64_t y, int64_t rows, int64_t y0, int64_t) {
                addCounts(Y + y * W, sw, wNew, Y + y * W, sw, wOld, X + y0 * W, sw, wx, rows * W,
                          carry);
            });
        }
    }

    // Output slices z0 .. z1 - 1. The y sums of the source slices live in a ring of 2 r.z + 1
    // slots (slot s mod (2 r.z + 1)), each computed once per chunk as the window of z moves.
    void chunk(Mask& out, int64_t z0, int64_t z1) const {
        const int64_t rz = mR[2], nz = mNz, sw = mSliceWords, ringSize = 2 * rz + 1;
        const int64_t slotWords = int64_t(mWidthY) * sw;
        Scratch s;
        if (mR[1] > 0) s.x.resize(size_t(mWidthX * sw));
        s.carry.resize(size_t(std::max(sw, kStripWords)));
        if (mR[0] > 1) {
            s.ext.resize(size_t(mExtWords * mNy));
            s.shifted.resize(size_t(sw));
        }
        s.acc.resize(size_t(mWidthZ * kStripWords));
        s.eq.resize(size_t(kStripWords));
        std::vector<uint64_t> ring(size_t(ringSize * slotWords));
        auto slot = [&](int64_t src) { return ring.data() + (src % ringSize) * slotWords; };
        auto clampZ = [&](int64_t v) { return std::min(std::max<int64_t>(v, 0), nz - 1); };
        const uint64_t threshold = uint64_t(mSize / 2);
        const uint64_t last = mMask.lastWordMask();
        std::vector<const uint64_t*> sources(static_cast<size_t>(ringSize));
        int64_t next = clampZ(z0 - rz);  // the next source slice to sum
        for (int64_t z = z0; z < z1; ++z) {
            for (; next <= clampZ(z + rz); ++next) ySums(next, slot(next), s);
            for (int64_t dz = -rz; dz <= rz; ++dz) sources[size_t(dz + rz)] = slot(clampZ(z + dz));
            uint64_t* dst = out.row(0, z);
            // Strips of words keep the running z sums in L1 while the sources stream from L2.
            for (int64_t i0 = 0; i0 < sw; i0 += kStripWords) {
                const int64_t n = std::min(kStripWords, sw - i0);
                const uint64_t* count = sources[0] + i0;
                int64_t countStride = sw;
                if (ringSize > 1) {
                    uint64_t* acc = s.acc.data();
                    addCounts(acc, kStripWords, widthOf(2 * mMaxY), sources[0] + i0, sw, mWidthY,
                              sources[1] + i0, sw, mWidthY, n, s.carry.data());
                    for (int64_t k = 2; k < ringSize; ++k)
                        addCounts(acc, kStripWords, widthOf((k + 1) * mMaxY), acc, kStripWords,
                                  widthOf(k * mMaxY), sources[size_t(k)] + i0, sw, mWidthY, n,
                                  s.carry.data());
                    count = acc;
                    countStride = kStripWords;
                }
                compareCounts(count, countStride, mWidthZ, threshold, dst + i0, s.eq.data(), n);
            }
            for (int64_t y = 0; y < mNy; ++y) dst[y * mWords + mWords - 1] &= last;
        }
    }

    const Mask& mMask;
    std::array<int64_t, 3> mR;
    int64_t mWords, mNx, mNy, mNz, mSliceWords;
    int64_t mMaxX = 1, mMaxY = 1, mSize = 1, mExtWords = 0;
    int mWidthX = 1, mWidthY = 1, mWidthZ = 1;
};

}  // namespace

Mask medianMask(const Mask& mask, const std::array<int64_t, 3>& radius, bool threaded) {
    for (int a = 0; a < 3; ++a)
        if (radius[size_t(a)] < 0 || radius[size_t(a)] > kMaxMedianRadius)
            throw InputError("median radius " + std::to_string(radius[size_t(a)]) +
                             " voxels along " + std::string(1, char('x' + a)) +
                             " is not valid; valid: 0 to " + std::to_string(kMaxMedianRadius));
    if (mask.empty() || (radius[0] == 0 && radius[1] == 0 && radius[2] == 0)) return mask;
    Mask out(mask.dims(), mask.geometry());
    Median(mask, radius).run(out, threaded);
    return out;
}

std::array<int64_t, 3> medianRadius(double radius, RadiusUnit unit, const glm::dvec3& spacing) {
    const std::string unitName = unit == RadiusUnit::Voxels ? " voxels" : " mm";
    if (!std::isfinite(radius) || radius < 0)
        throw InputError("median radius " + std::to_string(radius) + unitName +
                         " is not valid; valid: a finite radius >= 0");
    std::array<int64_t, 3> r{};
    if (unit == RadiusUnit::Voxels) {
        if (radius != std::floor(radius) || radius > double(kMaxMedianRadius))
            throw InputError("median radius " + std::to_string(radius) +
                             " voxels is not valid; valid: an integer from 0 to " +
                             std::to_string(kMaxMedianRadius));
        r.fill(int64_t(radius));
        return r;
    }
    for (int a = 0; a < 3; ++a) {
        const double s = spacing[a];
        if (!std::isfinite(s) || s <= 0)
            throw InputError("median radius in mm: spacing " + std::to_string(s) + " mm along " +
                             std::string(1, char('x' + a)) +
                             " is not valid; valid: finite and > 0");
        const double v = std::floor(radius / s + 1e-9);
        if (!(v <= double(kMaxMedianRadius)))
            throw InputError("median radius " + std::to_string(radius) + " mm is " +
                             std::to_string(v) + " voxels along " + std::string(1, char('x' + a)) +
                             "; valid: up to " + std::to_string(kMaxMedianRadius) + " voxels");
        r[size_t(a)] = int64_t(v);
    }
    return r;
}

}  // namespace cryoatlas::segment

// Gaussian smoothing (gaussianMask): three separable passes in float over halo tiles.
namespace cryoatlas::segment {

namespace {

// Kernel taps per side beyond which a sigma is almost surely a unit mistake (mm read as voxels):
// the direct convolution costs 2 r + 1 multiply-adds per voxel and pass.
constexpr int64_t kMaxGaussianRadius = 512;

// Relative cost per value of the passes (2 r + 1 taps each), for the tile chooser.
SeparableCost gaussianCost(const std::array<int64_t, 3>& r) {
    return {double(2 * r[0] + 1), double(2 * r[1] + 1), double(2 * r[2] + 1),
            int64_t(sizeof(float))};
}

struct GaussianScratch {
    std::vector<float> g;    // y-smoothed slices: haloed z * interior y * interior x
    std::vector<float> f;    // x-smoothed rows of one slice: haloed y * interior x
    std::vector<float> v;    // one row, 0/1, clamped at the ends: interior x + 2 r.x
    std::vector<float> acc;  // one output slice: interior y * interior x
};

class Gaussian {
public:
    Gaussian(const Mask& mask, double sigmaMm) : mSrc(mask) {
        for (int a = 0; a < 3; ++a) {
            const double sigma = sigmaMm / mask.geometry().spacing[a];
            const double r = std::floor(3 * sigma * (1 + 1e-9));
            if (!(r <= double(kMaxGaussianRadius)))
                throw InputError("gaussian sigma " + std::to_string(sigmaMm) + " mm is " +
                                 std::to_string(sigma) + " voxels along " +
                                 std::string(1, char('x' + a)) + ", a kernel radius (3 sigma) " +
                                 "of more than the " + std::to_string(kMaxGaussianRadius) +
                                 " voxels supported; valid: a smaller sigma");
            mR[size_t(a)] = int64_t(r);
            // Weights in double, normalised over the truncated kernel in a fixed order, then
            // rounded once to float.
            std::vector<double> e(size_t(2 * mR[size_t(a)] + 1));
            double sum = 0;
            for (int64_t i = -mR[size_t(a)]; i <= mR[size_t(a)]; ++i) {
                const double t = double(i) / sigma;
                sum += e[size_t(i + mR[size_t(a)])] = std::exp(-0.5 * t * t);
            }
            mW[size_t(a)].resize(e.size());
            for (size_t i = 0; i < e.size(); ++i) mW[size_t(a)][i] = float(e[i] / sum);
        }
        // The x pass of an all-set neighbourhood: the same sum, in the same order.
        mFullX = 0;
        for (float w : mW[0]) mFullX += w * 1.0f;
    }

    bool identity() const { return mR[0] == 0 && mR[1] == 0 && mR[2] == 0; }
    Dims halo() const { return {mR[0], mR[1], mR[2]}; }
    SeparableCost cost() const { return gaussianCost(mR); }

    Mask run(const HaloTiling& tiling, bool threaded) const {
        Mask out(mSrc.dims(), mSrc.geometry());
        tbb::enumerable_thread_specific<GaussianScratch> scratch;
        forEachHaloTile(
            tiling, [&](const HaloTile& t) { tile(t, scratch.local(), out); }, threaded);
        return out;
    }

private:
    // f[i] = sum over taps k (ascending) of w[k] * m(clamp(x0 + i - r + k)) for i in [0, tx):
    // every value is a function of the row alone, summed in one fixed order, whatever the tile.
    // Returns whether any value is non-zero.
    bool xPass(const uint64_t* row, int64_t x0, int64_t x1, float* f, GaussianScratch& s) const {
        const int64_t nx = mSrc.dim(0), r = mR[0], tx = x1 - x0;
        const VoxelBox reach{{std::max<int64_t>(0, x0 - r), 0, 0}, {std::min(nx, x1 + r), 1, 1}};
        bool any = false, all = true;
        for (int64_t w = reach.begin[0] >> 6; w <= (reach.end[0] - 1) >> 6; ++w) {
            const uint64_t m = wordRangeMask(w, reach.begin[0], reach.end[0]);
            any |= (row[w] & m) != 0;
            all &= (row[w] & m) == m;
        }
        if (!any || all) {
            std::fill(f, f + tx, any ? mFullX : 0.0f);
            return any;
        }
        float* v = s.v.data();
        for (int64_t t = 0; t < tx + 2 * r; ++t) {
            const int64_t x = std::clamp<int64_t>(x0 - r + t, 0, nx - 1);
            v[t] = float((row[x >> 6] >> (x & 63)) & 1);
        }
        std::fill(f, f + tx, 0.0f);
        const float* w = mW[0].data();
        for (int64_t k = 0; k <= 2 * r; ++k) {
            const float wk = w[k];
            const float* __restrict src = v + k;
            float* __restrict dst = f;
            for (int64_t i = 0; i < tx; ++i) dst[i] += wk * src[i];
        }
        return true;
    }

    void tile(const HaloTile& t, GaussianScratch& s, Mask& out) const {
        const VoxelBox& in = t.interior;
        const VoxelBox& hb = t.haloed;
        // An all-clear or all-set neighbourhood smooths to about 0 or 1: decided by a word scan.
        if (!boxHasAny(mSrc, hb)) return;
        if (!boxHasAny(mSrc, hb, true)) return setBox(out, in);
        const int64_t ny = mSrc.dim(1), nz = mSrc.dim(2);
        const int64_t x0 = in.begin[0], tx = in.end[0] - x0;
        const int64_t y0 = in.begin[1], ty = in.end[1] - y0;
        const int64_t z0 = in.begin[2], tz = in.end[2] - z0;
        const int64_t ya = hb.begin[1], ly = hb.end[1] - ya;
        const int64_t za = hb.begin[2], lz = hb.end[2] - za;
        const int64_t ry = mR[1], rz = mR[2], plane = tx * ty;
        s.g.resize(std::max(s.g.size(), size_t(lz * plane)));
        s.f.resize(std::max(s.f.size(), size_t(ly * tx)));
        s.v.resize(std::max(s.v.size(), size_t(tx + 2 * mR[0])));
        s.acc.resize(std::max(s.acc.size(), size_t(plane)));

        // x then y, one haloed slice at a time, into the interior (x, y) of g.
        for (int64_t zi = 0; zi < lz; ++zi) {
            bool sliceAny = false;
            for (int64_t yi = 0; yi < ly; ++yi)
                sliceAny |= xPass(mSrc.row(ya + yi, za + zi), x0, x0 + tx, s.f.data() + yi * tx, s);
            float* g = s.g.data() + zi * plane;
            std::fill(g, g + plane, 0.0f);
            if (!sliceAny) continue;
            for (int64_t yo = 0; yo < ty; ++yo) {
                float* __restrict dst = g + yo * tx;
                for (int64_t k = 0; k <= 2 * ry; ++k) {
                    const int64_t yy = std::clamp<int64_t>(y0 + yo - ry + k, 0, ny - 1) - ya;
                    const float wk = mW[1][size_t(k)];
                    const float* __restrict src = s.f.data() + yy * tx;
                    for (int64_t i = 0; i < tx; ++i) dst[i] += wk * src[i];
                }
            }
        }

        // z, then the threshold into the tile's own words of the output.
        float* __restrict acc = s.acc.data();
        for (int64_t zo = 0; zo < tz; ++zo) {
            std::fill(acc, acc + plane, 0.0f);
            for (int64_t k = 0; k <= 2 * rz; ++k) {
                const int64_t zz = std::clamp<int64_t>(z0 + zo - rz + k, 0, nz - 1) - za;
                const float wk = mW[2][size_t(k)];
                const float* __restrict src = s.g.data() + zz * plane;
                for (int64_t i = 0; i < plane; ++i) acc[i] += wk * src[i];
            }
            for (int64_t yo = 0; yo < ty; ++yo) {
                uint64_t* row = out.row(y0 + yo, z0 + zo);
                const float* a = acc + yo * tx;
                for (int64_t i = 0; i < tx; ++i)
                    if (a[i] >= 0.5f) row[(x0 + i) >> 6] |= uint64_t(1) << ((x0 + i) & 63);
            }
        }
    }

    const Mask& mSrc;
    std::array<int64_t, 3> mR{0, 0, 0};
    std::array<std::vector<float>, 3> mW;
    float mFullX = 1;
};

Mask gaussian(const Mask& mask, double sigmaMm, const Dims* tileSize, bool threaded) {
    if (!std::isfinite(sigmaMm) || sigmaMm <= 0)
        throw InputError("gaussian sigma " + std::to_string(sigmaMm) +
                         " mm is not valid; valid: finite and > 0");
    for (int a = 0; a < 3; ++a) {
        const double s = mask.geometry().spacing[a];
        if (!std::isfinite(s) || s <= 0)
            throw InputError("gaussian smoothing: spacing " + std::to_string(s) + " mm along " +
                             std::string(1, char('x' + a)) +
                             " is not valid; valid: finite and > 0");
    }
    const Gaussian g(mask, sigmaMm);
    if (mask.empty() || g.identity()) return mask;
    const HaloTiling tiling = tileSize ? HaloTiling(mask.dims(), g.halo(), *tileSize)
                                       : chooseHaloTiling(mask.dims(), g.halo(), g.cost());
    return g.run(tiling, threaded);
}

}  // namespace

Mask gaussianMask(const Mask& mask, double sigmaMm, bool threaded) {
    return gaussian(mask, sigmaMm, nullptr, threaded);
}

namespace detail {

Mask gaussianMaskWithTiles(const Mask& mask, double sigmaMm, const Dims& tileSize, bool threaded) {
    return gaussian(mask, sigmaMm, &tileSize, threaded);
}

}  // namespace detail

}  // namespace cryoatlas::segment
