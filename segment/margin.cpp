#include "segment/margin.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include "atlas/core/error.h"
#include "segment/halo_tiles.h"
#include "segment/morphology.h"
#include "segment/structuring_element.h"

namespace cryoatlas::segment {

namespace {

// The radius tolerance of structuring_element.cpp: a voxel centre exactly at distance d (d = 3 *
// 0.33 mm) is within d despite rounding.
constexpr double kRadiusTolerance = 1e-9;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Up to this halo (voxels) along y or z, a pass takes the minimum over the 2 h + 1 offsets
// directly, vectorised along whole rows or slices; beyond it the lower envelope, O(1) per value
// but sequential, is faster (measured on 256^3 masks of balls: window 0.99 s against envelope
// 1.07 s at h = 32, 1.54 s against 1.45 s at h = 48).
constexpr int64_t kWindowMaxHalo = 32;

// Costs of the passes per value, in units of one window offset on one value pair (see cost()),
// and of dilateMask per x-run and output word in the same units. Measured with one thread on
// masks of balls: a unit takes 0.3 ns on 256^3 and 0.35 to 0.5 ns on 512^3 (more cache misses),
// a run-word 0.33 ns and 0.23 ns (longer vector loops); 0.7 splits the difference, and near the
// break-even either choice is within a factor of 1.5 of the other.
constexpr double kXPassCost = 2;
constexpr double kEnvelopeCostPerInput = 24;
constexpr double kEnvelopeCostPerOutput = 6;
constexpr double kMorphologyCostPerRunWord = 0.7;
// The morphology refuses balls of more x-runs than this (morphology.cpp).
constexpr double kMorphologyMaxRuns = double(1 << 17);

constexpr int64_t kFar = int64_t(1) << 40;  // a position no source is near

struct Scratch {
    std::vector<double> g;      // the y pass: haloed z planes of interior y rows of interior x
    std::vector<double> f;      // the x pass of one haloed slice: haloed y rows of interior x
    std::vector<double> plane;  // interior y rows of interior x: a y-pass or z-pass result
    std::vector<uint8_t> rowAny, planeAny, colAny;  // which rows / planes / columns are finite
    std::vector<int64_t> rows, planes, cand;        // the same as lists; one column's candidates
    std::vector<int64_t> v;                         // envelope: apex positions of its parabolas,
    std::vector<double> fv, key, zn, zd;  // their values, value + w q^2, left interval ends
};

class Margin {
public:
    Margin(const Mask& mask, double distanceMm, bool shrink, int64_t windowMaxHalo)
        : mSrc(mask), mShrink(shrink) {
        const double rt = std::abs(distanceMm) * (1 + kRadiusTolerance);
        mR2 = rt * rt;
        for (int a = 0; a < 3; ++a) {
            const double s = mask.geometry().spacing[a];
            mW[a] = s * s;
            // sq[d] = (d s)^2, the ball's own arithmetic, or infinity beyond the threshold: such
            // an offset can never be within the distance, so it is not a candidate at all.
            const int64_t n = mask.dim(a);
            std::vector<double>& sq = mSq[size_t(a)];
            sq.assign(size_t(n + 2), kInf);
            int64_t h = 0;
            for (int64_t d = 0; d <= n; ++d) {
                const double t = double(d) * s;
                if (!(t * t <= mR2)) break;
                sq[size_t(d)] = t * t;
                h = d;
            }
            mHalo[size_t(a)] = std::min(h, std::max<int64_t>(0, n - 1));
        }
        mWindow[1] = mHalo[1] <= windowMaxHalo;
        mWindow[2] = mHalo[2] <= windowMaxHalo;
    }

    const Dims& halo() const { return mHalo; }

    // Per-value costs of the passes for the tile chooser (see SeparableCost): a window pass
    // costs half a unit per offset and value (two doubles per vector operation), an envelope
    // kEnvelopeCostPerInput per value it is built from (the output of the pass before) and
    // kEnvelopeCostPerOutput per value it emits.
    SeparableCost cost() const {
        SeparableCost c{kXPassCost, 0, 0, int64_t(sizeof(double))};
        for (int a = 1; a <= 2; ++a) {
            double& before = a == 1 ? c.x : c.y;
            double& own = a == 1 ? c.y : c.z;
            if (mWindow[a]) {
                own += 0.5 * double(2 * mHalo[size_t(a)] + 1);
            } else {
                before += kEnvelopeCostPerInput;
                own += kEnvelopeCostPerOutput;
            }
        }
        return c;
    }

    Mask run(const HaloTiling& tiling, bool threaded) const {
        Mask out(mSrc.dims(), mSrc.geometry());
        tbb::enumerable_thread_specific<Scratch> scratch;
        forEachHaloTile(
            tiling, [&](const HaloTile& t) { tile(t, scratch.local(), out); }, threaded);
        return out;
    }

private:
    // Lower envelope of the parabolas f[q * stride] + w (p - q)^2 over the candidates q =
    // idx[0 .. m) (ascending, finite f), evaluated at p in [p0, p1) as emit(p, value)
    // (Felzenszwalb-Huttenlocher). Interval ends are kept as fractions (numerator, positive
    // denominator) and compared cross-multiplied, so there is no division. The envelope only
    // chooses the candidate: value is the least f[q] + sq[|p - q|] of the chosen q and its two
    // neighbours on the envelope, so rounding in the intersections matters only between
    // candidates that tie to within rounding, and those are all evaluated. A candidate of
    // value 0 (a source in this very row or column) beats every candidate on its far side for
    // every p on its near side, so the outputs up to it are emitted at once and the envelope
    // restarts from it: inside objects and background, most candidates are such zeros and cost
    // a push and an emit, not an envelope update.
    template <typename Emit>
    static void envelope(const double* f, int64_t stride, const int64_t* idx, int64_t m, double w,
                         const double* sq, int64_t p0, int64_t p1, Scratch& s, Emit&& emit) {
        int64_t* v = s.v.data();
        double* fv = s.fv.data();
        double* key = s.key.data();
        double* zn = s.zn.data();
        double* zd = s.zd.data();
        const double w2 = 2 * w;
        int64_t k = -1, next = p0;  // top of the stack; the first output not yet emitted
        auto emitUpTo = [&](int64_t end) {
            if (k < 0) return;
            int64_t j = 0;
            for (int64_t p = next; p < std::min(end, p1); ++p) {
                while (j < k && zn[j + 1] < double(p) * zd[j + 1]) ++j;
                auto value = [&](int64_t i) { return fv[i] + sq[p > v[i] ? p - v[i] : v[i] - p]; };
                double best = value(j);
                if (j > 0) best = std::min(best, value(j - 1));
                if (j < k) best = std::min(best, value(j + 1));
                emit(p, best);
            }
            next = std::max(next, end);
        };
        for (int64_t c = 0; c < m && next < p1; ++c) {
            const int64_t q = idx[c];
            const double fq = f[q * stride];
            const double kq = fq + w * double(q) * double(q);
            double num = 0, den = 1;
            while (k >= 0) {
                num = kq - key[k];
                den = w2 * double(q - v[k]);
                // The top parabola is hidden when the new one overtakes it before its interval
                // begins (the bottom one's interval begins at -infinity).
                if (k > 0 && num * zd[k] <= zn[k] * den)
                    --k;
                else
                    break;
            }
            ++k;
            v[k] = q;
            fv[k] = fq;
            key[k] = kq;
            zn[k] = num;
            zd[k] = den;
            if (fq == 0) {
                emitUpTo(q + 1);
                v[0] = q;
                fv[0] = fq;
                key[0] = kq;
                k = 0;
            }
        }
        emitUpTo(p1);
    }

    // dst[i] = min over offsets d in [-h, h] with q + d in [0, n) and any[q + d] of
    // src[(q + d) * stride + i] + sq[|d|], for i in [0, count): the window pass, one output row
    // (y pass) or slice (z pass) at a time, vectorised along it.
    static void windowMin(const double* src, int64_t stride, const uint8_t* any, int64_t n,
                          int64_t q, int64_t h, const double* sq, double* __restrict dst,
                          int64_t count) {
        std::fill(dst, dst + count, kInf);
        for (int64_t d = -h; d <= h; ++d) {
            const int64_t r = q + d;
            if (r < 0 || r >= n || !any[r]) continue;
            const double c = sq[d < 0 ? -d : d];
            const double* __restrict a = src + r * stride;
            for (int64_t i = 0; i < count; ++i) dst[i] = std::min(dst[i], a[i] + c);
        }
    }

    // The source bits of word w of a row within [xa, xb): set voxels, or when shrinking unset
    // voxels inside the volume.
    uint64_t sourceWord(const uint64_t* row, int64_t w, int64_t xa, int64_t xb) const {
        return (mShrink ? ~row[w] : row[w]) & wordRangeMask(w, xa, xb);
    }

    // The x pass of one row: f[i] = (d sx)^2 for the distance d from x0 + i to the nearest source
    // in [xa, xb), or infinity beyond the halo. Word by word: a word of sources gives zeros, a
    // word with no source in reach infinities, and only the others are resolved bit by bit (from
    // the nearest source bits on either side). Returns whether any f[i] is finite.
    bool xPass(const uint64_t* row, int64_t xa, int64_t xb, int64_t x0, int64_t x1,
               double* f) const {
        const int64_t wa = xa >> 6, wb = (xb - 1) >> 6, h = mHalo[0];
        const double* sq = mSq[0].data();
        uint64_t any = 0;
        for (int64_t w = wa; w <= wb; ++w) any |= sourceWord(row, w, xa, xb);
        if (!any) {
            std::fill(f, f + (x1 - x0), kInf);
            return false;
        }
        int64_t last = -kFar;  // the last source before the current word
        for (int64_t w = (x0 >> 6) - 1; w >= wa; --w)
            if (const uint64_t b = sourceWord(row, w, xa, xb)) {
                last = (w << 6) + 63 - std::countl_zero(b);
                break;
            }
        bool finite = false;
        for (int64_t w = x0 >> 6; (w << 6) < x1; ++w) {
            const int64_t base = w << 6, bits = std::min<int64_t>(64, x1 - base);
            const uint64_t cur = sourceWord(row, w, xa, xb);
            double* fw = f + (base - x0);
            int64_t next = kFar;  // the first source after the current word, if within reach
            for (int64_t v = w + 1; v <= wb && (v << 6) - (base + 63) <= h; ++v)
                if (const uint64_t b = sourceWord(row, v, xa, xb)) {
                    next = (v << 6) + std::countr_zero(b);
                    break;
                }
            const uint64_t all = bits == 64 ? ~uint64_t(0) : (uint64_t(1) << bits) - 1;
            if (cur == all) {
                std::fill(fw, fw + bits, sq[0]);
                finite = true;
            } else if (cur == 0 && base - last > h && next - (base + bits - 1) > h) {
                std::fill(fw, fw + bits, kInf);
            } else {
                for (int64_t i = 0; i < bits; ++i) {
                    const uint64_t lo = cur & ((uint64_t(2) << i) - 1), hi = cur >> i;
                    const int64_t left = lo ? i - (63 - std::countl_zero(lo)) : base + i - last;
                    const int64_t right = hi ? std::countr_zero(hi) : next - base - i;
                    const int64_t d = std::min({left, right, h + 1});
                    fw[i] = sq[d];
                    finite |= d <= h;
                }
            }
            if (cur) last = base + 63 - std::countl_zero(cur);
        }
        return finite;
    }

    // Thresholds one slice of squared distances (interior y rows of tx values) into the tile's
    // words of output slice z: set iff within the distance (growing) or not (shrinking).
    void emitSlice(const double* d, int64_t tx, int64_t ty, int64_t x0, int64_t y0, int64_t z,
                   Mask& out) const {
        const double R2 = mR2;
        for (int64_t yi = 0; yi < ty; ++yi) {
            uint64_t* row = out.row(y0 + yi, z) + (x0 >> 6);
            const double* dr = d + yi * tx;
            for (int64_t k = 0; 64 * k < tx; ++k) {
                const int64_t bits = std::min<int64_t>(64, tx - 64 * k);
                uint64_t word = 0;
                for (int64_t b = 0; b < bits; ++b) word |= uint64_t(dr[64 * k + b] <= R2) << b;
                if (mShrink) word = ~word & (bits == 64 ? ~uint64_t(0) : (uint64_t(1) << bits) - 1);
                row[k] |= word;
            }
        }
    }

    void tile(const HaloTile& t, Scratch& s, Mask& out) const {
        const VoxelBox& in = t.interior;
        const VoxelBox& hb = t.haloed;
        // Tiles decided by a word scan: no source in reach, or nothing to decide.
        if (!mShrink) {
            if (!boxHasAny(mSrc, hb)) return;
            if (!boxHasAny(mSrc, in, true)) return setBox(out, in);
        } else {
            if (!boxHasAny(mSrc, in)) return;
            if (!boxHasAny(mSrc, hb, true)) return setBox(out, in);
        }
        const int64_t x0 = in.begin[0], x1 = in.end[0], tx = x1 - x0;
        const int64_t y0 = in.begin[1], ty = in.end[1] - y0;
        const int64_t z0 = in.begin[2], tz = in.end[2] - z0;
        const int64_t xa = hb.begin[0], xb = hb.end[0];
        const int64_t ya = hb.begin[1], ly = hb.end[1] - ya;
        const int64_t za = hb.begin[2], lz = hb.end[2] - za;
        const int64_t plane = tx * ty, qy = y0 - ya, qz = z0 - za;
        const bool yWindow = mWindow[1], zWindow = mWindow[2];
        const double R2 = mR2;
        auto atLeast = [](auto& vec, int64_t n) {
            if (vec.size() < size_t(n)) vec.resize(size_t(n));
        };
        atLeast(s.g, lz * plane);
        atLeast(s.f, ly * tx);
        atLeast(s.plane, plane);
        atLeast(s.rowAny, ly);
        atLeast(s.planeAny, lz);
        if (!zWindow) s.colAny.assign(size_t(plane), 0);
        if (!yWindow || !zWindow) {
            const int64_t longest = std::max(ly, lz);
            for (auto* vec : {&s.rows, &s.planes, &s.cand, &s.v}) atLeast(*vec, longest);
            for (auto* vec : {&s.fv, &s.key, &s.zn, &s.zd}) atLeast(*vec, longest);
        }
        int64_t planeCount = 0;

        // x and y passes, one haloed slice at a time, into the planes of g.
        for (int64_t zi = 0; zi < lz; ++zi) {
            int64_t rowCount = 0;
            for (int64_t yi = 0; yi < ly; ++yi) {
                const bool any =
                    xPass(mSrc.row(ya + yi, za + zi), xa, xb, x0, x1, s.f.data() + yi * tx);
                s.rowAny[size_t(yi)] = any;
                if (any && !yWindow) s.rows[size_t(rowCount)] = yi;
                rowCount += any;
            }
            s.planeAny[size_t(zi)] = rowCount > 0;
            if (rowCount == 0) continue;
            if (!zWindow) s.planes[size_t(planeCount++)] = zi;
            double* p = s.g.data() + zi * plane;
            if (yWindow) {
                for (int64_t yo = 0; yo < ty; ++yo)
                    windowMin(s.f.data(), tx, s.rowAny.data(), ly, qy + yo, mHalo[1], mSq[1].data(),
                              p + yo * tx, tx);
            } else {
                for (int64_t xi = 0; xi < tx; ++xi) {
                    // This column's finite values, among the rows that have any.
                    int64_t m = 0;
                    for (int64_t r = 0; r < rowCount; ++r) {
                        const int64_t yi = s.rows[size_t(r)];
                        if (s.f[size_t(yi * tx + xi)] < kInf) s.cand[size_t(m++)] = yi;
                    }
                    if (m == 0) {
                        for (int64_t yo = 0; yo < ty; ++yo) p[yo * tx + xi] = kInf;
                        continue;
                    }
                    envelope(s.f.data() + xi, tx, s.cand.data(), m, mW[1], mSq[1].data(), qy,
                             qy + ty, s,
                             [&](int64_t q, double value) { p[(q - qy) * tx + xi] = value; });
                }
            }
            if (!zWindow)  // drop what is already beyond the distance: fewer parabolas along z
                for (int64_t c = 0; c < plane; ++c) {
                    const bool near = p[c] <= R2;
                    if (!near) p[c] = kInf;
                    s.colAny[size_t(c)] |= near;
                }
        }

        // z pass and threshold, into the tile's own words of the output.
        if (zWindow) {
            for (int64_t zo = 0; zo < tz; ++zo) {
                windowMin(s.g.data(), plane, s.planeAny.data(), lz, qz + zo, mHalo[2],
                          mSq[2].data(), s.plane.data(), plane);
                emitSlice(s.plane.data(), tx, ty, x0, y0, z0 + zo, out);
            }
            return;
        }
        for (int64_t yi = 0; yi < ty; ++yi)
            for (int64_t xi = 0; xi < tx; ++xi) {
                const int64_t x = x0 + xi, y = y0 + yi, c = yi * tx + xi;
                const uint64_t bit = uint64_t(1) << (x & 63);
                if (!s.colAny[size_t(c)]) {
                    if (mShrink)
                        for (int64_t z = z0; z < z0 + tz; ++z) out.row(y, z)[x >> 6] |= bit;
                    continue;
                }
                const double* col = s.g.data() + c;
                int64_t m = 0;
                for (int64_t r = 0; r < planeCount; ++r) {
                    const int64_t zi = s.planes[size_t(r)];
                    if (col[zi * plane] < kInf) s.cand[size_t(m++)] = zi;
                }
                envelope(col, plane, s.cand.data(), m, mW[2], mSq[2].data(), qz, qz + tz, s,
                         [&](int64_t q, double value) {
                             if ((value <= R2) != mShrink) out.row(y, za + q)[x >> 6] |= bit;
                         });
            }
    }

    const Mask& mSrc;
    bool mShrink;
    double mR2 = 0;
    double mW[3] = {1, 1, 1};
    std::vector<double> mSq[3];
    Dims mHalo{0, 0, 0};
    bool mWindow[3] = {true, true, true};
};

void validate(const Mask& mask, double distanceMm) {
    if (!std::isfinite(distanceMm))
        throw InputError("margin distance " + std::to_string(distanceMm) +
                         " mm is not valid; valid: a finite distance in mm (> 0 grows, < 0 "
                         "shrinks, 0 is the identity)");
    for (int a = 0; a < 3; ++a) {
        const double s = mask.geometry().spacing[a];
        if (!std::isfinite(s) || s <= 0)
            throw InputError("margin: spacing " + std::to_string(s) + " mm along " +
                             std::string(1, char('x' + a)) +
                             " is not valid; valid: finite and > 0");
    }
}

// How many x-runs the ball of squared radius r2 has in this volume: the (dy, dz) pairs within
// it, |dy| and |dz| clipped to the volume as the morphology clips them.
double ballRuns(const Mask& mask, double r2) {
    const glm::dvec3 s = mask.geometry().spacing;
    double runs = 0;
    for (int64_t dz = 0; dz < mask.dim(2); ++dz) {
        const double t = double(dz) * s.z, rest = r2 - t * t;
        if (!(rest >= 0)) break;
        const double dy = std::min(std::floor(std::sqrt(rest) / s.y), double(mask.dim(1) - 1));
        runs += (dz == 0 ? 1 : 2) * (2 * dy + 1);
    }
    return runs;
}

Mask margin(const Mask& mask, double distanceMm, const detail::MarginTuning& tuning,
            bool threaded) {
    validate(mask, distanceMm);
    if (distanceMm == 0 || mask.empty()) return mask;
    const Margin m(mask, distanceMm, distanceMm < 0,
                   tuning.windowMaxHalo < 0 ? kWindowMaxHalo : tuning.windowMaxHalo);
    const bool chosen = tuning.tileSize == Dims{0, 0, 0};
    const HaloTiling tiling = chosen ? chooseHaloTiling(mask.dims(), m.halo(), m.cost())
                                     : HaloTiling(mask.dims(), m.halo(), tuning.tileSize);
    if (tuning.allowMorphology && chosen) {
        // The same result from the bit-parallel morphology, where that is cheaper.
        const double rt = std::abs(distanceMm) * (1 + kRadiusTolerance);
        const double runs = ballRuns(mask, rt * rt);
        if (runs <= kMorphologyMaxRuns &&
            kMorphologyCostPerRunWord * runs * double(mask.wordCount()) <= tiling.estimatedWork()) {
            const StructuringElement ball =
                StructuringElement::ball(std::abs(distanceMm), RadiusUnit::Millimetres);
            return distanceMm > 0 ? dilateMask(mask, ball, threaded)
                                  : erodeMask(mask, ball, threaded);
        }
    }
    return m.run(tiling, threaded);
}

// a & ~b, word by word (both have zero padding, so the result has too).
Mask minus(Mask a, const Mask& b) {
    uint64_t* w = a.words();
    const uint64_t* v = b.words();
    for (int64_t i = 0; i < a.wordCount(); ++i) w[i] &= ~v[i];
    return a;
}

}  // namespace

Mask marginMask(const Mask& mask, double distanceMm, bool threaded) {
    return margin(mask, distanceMm, detail::MarginTuning{}, threaded);
}

namespace detail {

Mask marginMaskTuned(const Mask& mask, double distanceMm, const MarginTuning& tuning,
                     bool threaded) {
    return margin(mask, distanceMm, tuning, threaded);
}

}  // namespace detail

std::string shellSideName(ShellSide side) {
    switch (side) {
        case ShellSide::Inside:
            return "inside";
        case ShellSide::Outside:
            return "outside";
        case ShellSide::Centred:
            return "centred";
    }
    return "unknown";
}

ShellSide shellSideFromName(const std::string& name) {
    for (ShellSide s : {ShellSide::Inside, ShellSide::Outside, ShellSide::Centred})
        if (name == shellSideName(s)) return s;
    throw InputError("shell side '" + name + "' is unknown; valid: inside, outside, centred");
}

Mask hollowMask(const Mask& mask, double thicknessMm, ShellSide side, bool threaded) {
    if (!std::isfinite(thicknessMm) || thicknessMm <= 0)
        throw InputError("shell thickness " + std::to_string(thicknessMm) +
                         " mm is not valid; valid: finite and > 0");
    switch (side) {
        case ShellSide::Inside:
            return minus(mask, marginMask(mask, -thicknessMm, threaded));
        case ShellSide::Outside:
            return minus(marginMask(mask, thicknessMm, threaded), mask);
        case ShellSide::Centred:
            return minus(marginMask(mask, thicknessMm / 2, threaded),
                         marginMask(mask, -thicknessMm / 2, threaded));
    }
    throw UsageError("shell side " + std::to_string(int(side)) +
                     " is not one of inside, outside, centred");
}

}  // namespace cryoatlas::segment
