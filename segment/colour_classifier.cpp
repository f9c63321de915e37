// Colour classification: the bit table and the direct kernels; see colour_classifier.h.
#include "segment/colour_classifier.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"

#if defined(__x86_64__) && defined(__GNUC__)
#define CRYOATLAS_X86_KERNELS 1
#include <immintrin.h>
#endif

namespace cryoatlas::segment {

// ---- JSON and names ----

nlohmann::json toJson(const EllipsoidSet& set) {
    nlohmann::json list = nlohmann::json::array();
    for (const Ellipsoid& e : set.ellipsoids) list.push_back(toJson(e));
    return {{"ellipsoids", list}};
}

EllipsoidSet ellipsoidSetFromJson(const nlohmann::json& j) {
    if (!j.is_object() || !j.contains("ellipsoids") || !j["ellipsoids"].is_array())
        throw InputError("ellipsoid set JSON: expected {\"ellipsoids\": [ellipsoid, ...]}");
    EllipsoidSet set;
    const auto& list = j["ellipsoids"];
    for (size_t i = 0; i < list.size(); ++i) {
        try {
            set.ellipsoids.push_back(ellipsoidFromJson(list[i]));
        } catch (const InputError& e) {
            throw InputError("ellipsoid set JSON: ellipsoids[" + std::to_string(i) +
                             "]: " + e.what());
        }
    }
    return set;
}

std::string_view classifyMethodName(ClassifyMethod method) {
    switch (method) {
        case ClassifyMethod::Auto:
            return "auto";
        case ClassifyMethod::Direct:
            return "direct";
        case ClassifyMethod::Table:
            return "table";
    }
    return "auto";
}

ClassifyMethod parseClassifyMethod(std::string_view name) {
    for (ClassifyMethod m : {ClassifyMethod::Auto, ClassifyMethod::Direct, ClassifyMethod::Table})
        if (name == classifyMethodName(m)) return m;
    throw InputError("classify method: unknown \"" + std::string(name) +
                     "\" (valid: auto, direct, table)");
}

namespace detail {

std::string_view directKernelName(DirectKernel kernel) {
    switch (kernel) {
        case DirectKernel::Portable:
            return "portable";
        case DirectKernel::Avx2:
            return "avx2";
        case DirectKernel::Avx512:
            return "avx512";
    }
    return "portable";
}

std::vector<DirectKernel> supportedDirectKernels() {
    std::vector<DirectKernel> k{DirectKernel::Portable};
#ifdef CRYOATLAS_X86_KERNELS
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
        k.push_back(DirectKernel::Avx2);
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("avx512f") &&
        __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
        __builtin_cpu_supports("avx512vbmi"))
        k.push_back(DirectKernel::Avx512);
#endif
    return k;
}

DirectKernel bestDirectKernel() {
    static const DirectKernel best = supportedDirectKernels().back();
    return best;
}

}  // namespace detail

// ---- The bit table ----

namespace {

// Sets bits [first, last] (inclusive) of a bit array.
void setBits(uint64_t* words, int64_t first, int64_t last) {
    for (int64_t w = first >> 6; w <= last >> 6; ++w) {
        const int64_t a = std::max(first, w * 64) - w * 64,
                      b = std::min(last, w * 64 + 63) - w * 64;
        const uint64_t hiMask = b == 63 ? ~uint64_t(0) : (uint64_t(1) << (b + 1)) - 1;
        words[w] |= hiMask & ~((uint64_t(1) << a) - 1);
    }
}

// The members of one (g, b) row of a lattice form: an interval of r, exact (the form along r is
// c00 u^2 + beta u + gamma with c00 >= 0, a convex integer quadratic). Returns false when empty.
bool rowInterval(const LatticeForm& f, int g, int b, int& rFirst, int& rLast) {
    const int64_t u1 = g - f.origin[1], u2 = b - f.origin[2];
    int64_t ulo = f.lo[0] - f.origin[0], uhi = f.hi[0] - f.origin[0];
    auto p = [&](int64_t u0) { return f.evaluate(u0, u1, u2); };
    // The integer minimiser over [ulo, uhi].
    int64_t umin;
    if (f.c00 > 0) {
        const int64_t beta = f.c01 * u1 + f.c02 * u2 + f.b0;
        const double ustar = -double(beta) / (2.0 * double(f.c00));
        const int64_t a =
            std::clamp<int64_t>(int64_t(std::floor(std::clamp(ustar, -512.0, 512.0))), ulo, uhi);
        const int64_t c = std::min(a + 1, uhi);
        umin = p(c) < p(a) ? c : a;
        // Guard against the rounding of ustar: walk downhill (at most a step or two).
        while (umin > ulo && p(umin - 1) < p(umin)) --umin;
        while (umin < uhi && p(umin + 1) < p(umin)) ++umin;
    } else {
        umin = p(ulo) <= p(uhi) ? ulo : uhi;
    }
    if (p(umin) > f.threshold) return false;
    // Left end: the smallest u in [ulo, umin] with p(u) <= T (p is non-increasing there).
    int64_t l = ulo, h = umin;
    while (l < h) {
        const int64_t mid = l + (h - l) / 2;
        if (p(mid) <= f.threshold)
            h = mid;
        else
            l = mid + 1;
    }
    rFirst = int(l + f.origin[0]);
    l = umin;
    h = uhi;
    while (l < h) {
        const int64_t mid = l + (h - l + 1) / 2;
        if (p(mid) <= f.threshold)
            l = mid;
        else
            h = mid - 1;
    }
    rLast = int(l + f.origin[0]);
    return true;
}

}  // namespace

ColourTable::ColourTable(const EllipsoidSet& set, bool threaded) : mWords(size_t(kWordCount), 0) {
    parallelFor(
        0, 256, 4,
        [&](int64_t b) {
            uint64_t* plane = mWords.data() + b * 1024;  // 65536 bits per b plane, 4 words per row
            for (const Ellipsoid& e : set.ellipsoids) {
                const LatticeForm& f = e.lattice();
                if (f.empty() || b < f.lo[2] || b > f.hi[2]) continue;
                for (int g = f.lo[1]; g <= f.hi[1]; ++g) {
                    int r0, r1;
                    if (rowInterval(f, g, int(b), r0, r1)) setBits(plane + 4 * g, r0, r1);
                }
            }
        },
        threaded);
}

int64_t ColourTable::count() const {
    int64_t n = 0;
    for (uint64_t w : mWords) n += std::popcount(w);
    return n;
}

// ---- Row driver shared by the kernels ----

namespace {

struct RowJob {
    const Volume<Rgb8>* volume;
    Mask* mask;
    VoxelBox box;
    int64_t ny;
};

// One 64-voxel word of a row: the voxels [xs, xe) of word w. A full word is read in place; a
// partial one is copied into `buf` (zero elsewhere) and the result is masked to its voxels.
struct Word {
    const uint8_t* rgb;  // 192 bytes
    uint64_t valid;
};

inline Word wordAt(const Rgb8* row, int64_t w, int64_t xs, int64_t xe, uint8_t* buf) {
    if (xe - xs == 64) return {reinterpret_cast<const uint8_t*>(row + xs), ~uint64_t(0)};
    std::memset(buf, 0, 192);
    const int64_t off = xs - w * 64, n = xe - xs;
    std::memcpy(buf + 3 * off, row + xs, size_t(3 * n));
    const uint64_t bits = n == 64 ? ~uint64_t(0) : ((uint64_t(1) << n) - 1);
    return {buf, bits << off};
}

// Calls block(rgb192) -> bits for each word of rows [rb, re) of the job and stores the word.
template <typename Block>
inline void driveRows(const RowJob& job, int64_t rb, int64_t re, Block&& block) {
    alignas(64) uint8_t buf[192];
    const int64_t x0 = job.box.begin[0], x1 = job.box.end[0];
    for (int64_t r = rb; r < re; ++r) {
        const int64_t y = job.box.begin[1] + r % job.ny, z = job.box.begin[2] + r / job.ny;
        const Rgb8* src = &(*job.volume)(0, y, z);
        uint64_t* dst = job.mask->row(y, z);
        for (int64_t w = x0 >> 6; w <= (x1 - 1) >> 6; ++w) {
            // 4 KiB ahead (about 21 words): measured 25-35% faster on one thread than relying
            // on the hardware prefetcher alone. A prefetch past the buffer never faults; the
            // address is formed as an integer so no out-of-range pointer exists.
            __builtin_prefetch(
                reinterpret_cast<const void*>(reinterpret_cast<uintptr_t>(src + w * 64) + 4096));
            const Word word = wordAt(src, w, std::max(x0, w * 64), std::min(x1, w * 64 + 64), buf);
            dst[w] = block(word.rgb) & word.valid;
        }
    }
}

template <typename RowsFn>
Mask runRows(const Volume<Rgb8>& volume, const std::optional<VoxelBox>& region, bool threaded,
             RowsFn&& rows) {
    const VoxelBox box = resolveRegion(region, volume.dims());
    Mask mask(volume.dims(), volume.geometry());
    if (box.empty()) return mask;
    const RowJob job{&volume, &mask, box, box.end[1] - box.begin[1]};
    const int64_t nrows = job.ny * (box.end[2] - box.begin[2]);
    const int64_t grain = std::max<int64_t>(1, 65536 / (box.end[0] - box.begin[0]));
    parallelChunks(
        0, nrows, grain, [&](int64_t rb, int64_t re) { rows(job, rb, re); }, threaded);
    return mask;
}

// ---- Table lookup ----

void rowsTable(const RowJob& job, int64_t rb, int64_t re, const uint64_t* table) {
    driveRows(job, rb, re, [table](const uint8_t* p) {
        uint64_t bits = 0;
        for (int i = 0; i < 64; ++i) {
            const uint32_t idx =
                uint32_t(p[3 * i]) | uint32_t(p[3 * i + 1]) << 8 | uint32_t(p[3 * i + 2]) << 16;
            bits |= ((table[idx >> 6] >> (idx & 63)) & 1u) << i;
        }
        return bits;
    });
}

// ---- Portable direct kernel: the lattice forms in int64 ----

void rowsPortable(const RowJob& job, int64_t rb, int64_t re,
                  const std::vector<LatticeForm>& forms) {
    driveRows(job, rb, re, [&forms](const uint8_t* p) {
        uint64_t bits = 0;
        for (const LatticeForm& f : forms)
            for (int i = 0; i < 64; ++i)
                if (f.contains(p[3 * i], p[3 * i + 1], p[3 * i + 2])) bits |= uint64_t(1) << i;
        return bits;
    });
}

// ---- SIMD direct kernels: the same forms in exact double arithmetic ----

#ifdef CRYOATLAS_X86_KERNELS

// GCC 12 warns about the deliberately undefined lanes inside its own AVX-512 intrinsics.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

// Per-ellipsoid constants: box bytes, origin, the coefficients as exact doubles, and as floats
// for a filter. The float form differs from the exact one by at most
// ((1 + 2^-24)^6 - 1) * sum |terms| (one rounding per coefficient, at most five more per term
// in the Horner scheme) < 2^-21 * bound, bound = sum over the form's terms of |c| |u_i| |u_j| at
// the box's extreme |u|. So P_f <= tIn means inside and P_f > tOut means outside, with tIn, tOut =
// T -+ 2^-20 bound rounded outward; the rare voxels in between (about 1e-6 of the form's range
// around the boundary) are decided by the exact double form.
struct SimdForm {
    uint8_t lo[3], hi[3];
    int32_t o[3];
    double c00, c11, c22, c01, c02, c12, b0, b1, b2, t;
    float f00, f11, f22, f01, f02, f12, g0, g1, g2, tIn, tOut;
};

float floatBelow(double v) {
    float f = float(v);
    if (double(f) > v) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
    return f;
}

float floatAbove(double v) {
    float f = float(v);
    if (double(f) < v) f = std::nextafter(f, std::numeric_limits<float>::infinity());
    return f;
}

std::vector<SimdForm> simdForms(const std::vector<LatticeForm>& forms) {
    std::vector<SimdForm> out;
    for (const LatticeForm& f : forms) {
        SimdForm s{};
        double ext[3];
        for (int i = 0; i < 3; ++i) {
            s.lo[i] = uint8_t(f.lo[i]);
            s.hi[i] = uint8_t(f.hi[i]);
            s.o[i] = f.origin[i];
            ext[i] = std::max({1.0, double(f.origin[i] - f.lo[i]), double(f.hi[i] - f.origin[i])});
        }
        s.c00 = double(f.c00);
        s.c11 = double(f.c11);
        s.c22 = double(f.c22);
        s.c01 = double(f.c01);
        s.c02 = double(f.c02);
        s.c12 = double(f.c12);
        s.b0 = double(f.b0);
        s.b1 = double(f.b1);
        s.b2 = double(f.b2);
        s.t = double(f.threshold);
        s.f00 = float(s.c00);
        s.f11 = float(s.c11);
        s.f22 = float(s.c22);
        s.f01 = float(s.c01);
        s.f02 = float(s.c02);
        s.f12 = float(s.c12);
        s.g0 = float(s.b0);
        s.g1 = float(s.b1);
        s.g2 = float(s.b2);
        const double bound =
            std::fabs(s.c00) * ext[0] * ext[0] + std::fabs(s.c11) * ext[1] * ext[1] +
            std::fabs(s.c22) * ext[2] * ext[2] + std::fabs(s.c01) * ext[0] * ext[1] +
            std::fabs(s.c02) * ext[0] * ext[2] + std::fabs(s.c12) * ext[1] * ext[2] +
            std::fabs(s.b0) * ext[0] + std::fabs(s.b1) * ext[1] + std::fabs(s.b2) * ext[2];
        const double margin = std::ldexp(bound, -20);
        s.tIn = floatBelow(s.t - margin);
        s.tOut = floatAbove(s.t + margin);
        out.push_back(s);
    }
    return out;
}

// pshufb masks that gather channel ch of 16 voxels from three 16-byte vectors.
struct Shuffles {
    int8_t m[3][3][16];
};
constexpr Shuffles makeShuffles() {
    Shuffles s{};
    for (int ch = 0; ch < 3; ++ch)
        for (int v = 0; v < 3; ++v)
            for (int j = 0; j < 16; ++j) {
                const int src = 3 * j + ch;
                s.m[ch][v][j] = int8_t(src / 16 == v ? src % 16 : -128);
            }
    return s;
}
alignas(16) constexpr Shuffles kShuffles = makeShuffles();

// vpermt2b / vpermb indices that gather channel ch of 64 voxels from 192 bytes.
struct Permutes {
    uint8_t lo[3][64];   // index into the first 128 bytes
    uint8_t hi[3][64];   // index into the last 64 bytes
    uint64_t fromHi[3];  // lanes taken from the last 64 bytes
};
constexpr Permutes makePermutes() {
    Permutes p{};
    for (int ch = 0; ch < 3; ++ch)
        for (int j = 0; j < 64; ++j) {
            const int src = 3 * j + ch;
            p.lo[ch][j] = uint8_t(src & 127);
            p.hi[ch][j] = uint8_t(src >= 128 ? src - 128 : 0);
            if (src >= 128) p.fromHi[ch] |= uint64_t(1) << j;
        }
    return p;
}
alignas(64) constexpr Permutes kPermutes = makePermutes();

// ---- AVX2 + FMA: planes by pshufb, the box test on 32 bytes at a time, the float filter on 8
// voxels, the exact form on 4 doubles.

#define CRYOATLAS_AVX2 "avx2,fma"

__attribute__((target(CRYOATLAS_AVX2))) inline __m256 polyFloatAvx2(const SimdForm& f, __m256 u0,
                                                                    __m256 u1, __m256 u2) {
    const __m256 t0 = _mm256_fmadd_ps(
        _mm256_set1_ps(f.f00), u0,
        _mm256_fmadd_ps(_mm256_set1_ps(f.f01), u1,
                        _mm256_fmadd_ps(_mm256_set1_ps(f.f02), u2, _mm256_set1_ps(f.g0))));
    const __m256 t1 =
        _mm256_fmadd_ps(_mm256_set1_ps(f.f11), u1,
                        _mm256_fmadd_ps(_mm256_set1_ps(f.f12), u2, _mm256_set1_ps(f.g1)));
    const __m256 t2 = _mm256_fmadd_ps(_mm256_set1_ps(f.f22), u2, _mm256_set1_ps(f.g2));
    return _mm256_fmadd_ps(u0, t0, _mm256_fmadd_ps(u1, t1, _mm256_mul_ps(u2, t2)));
}

__attribute__((target(CRYOATLAS_AVX2))) inline __m256d polyAvx2(const SimdForm& f, __m256d u0,
                                                                __m256d u1, __m256d u2) {
    const __m256d t0 = _mm256_fmadd_pd(
        _mm256_set1_pd(f.c00), u0,
        _mm256_fmadd_pd(_mm256_set1_pd(f.c01), u1,
                        _mm256_fmadd_pd(_mm256_set1_pd(f.c02), u2, _mm256_set1_pd(f.b0))));
    const __m256d t1 =
        _mm256_fmadd_pd(_mm256_set1_pd(f.c11), u1,
                        _mm256_fmadd_pd(_mm256_set1_pd(f.c12), u2, _mm256_set1_pd(f.b1)));
    const __m256d t2 = _mm256_fmadd_pd(_mm256_set1_pd(f.c22), u2, _mm256_set1_pd(f.b2));
    return _mm256_fmadd_pd(u0, t0, _mm256_fmadd_pd(u1, t1, _mm256_mul_pd(u2, t2)));
}

// 8 plane bytes minus the origin, as int32.
__attribute__((target(CRYOATLAS_AVX2))) inline __m256i load8Avx2(const uint8_t* p, __m256i o) {
    int64_t raw;
    std::memcpy(&raw, p, 8);
    return _mm256_sub_epi32(_mm256_cvtepu8_epi32(_mm_cvtsi64_si128(raw)), o);
}

// The exact form on 8 voxels (the filter's fallback).
__attribute__((target(CRYOATLAS_AVX2), noinline)) uint32_t exact8Avx2(const SimdForm& f, __m256i r,
                                                                      __m256i g, __m256i b) {
    const __m256d t = _mm256_set1_pd(f.t);
    const __m256d pl = polyAvx2(f, _mm256_cvtepi32_pd(_mm256_castsi256_si128(r)),
                                _mm256_cvtepi32_pd(_mm256_castsi256_si128(g)),
                                _mm256_cvtepi32_pd(_mm256_castsi256_si128(b)));
    const __m256d ph = polyAvx2(f, _mm256_cvtepi32_pd(_mm256_extracti128_si256(r, 1)),
                                _mm256_cvtepi32_pd(_mm256_extracti128_si256(g, 1)),
                                _mm256_cvtepi32_pd(_mm256_extracti128_si256(b, 1)));
    return uint32_t(_mm256_movemask_pd(_mm256_cmp_pd(pl, t, _CMP_LE_OQ))) |
           uint32_t(_mm256_movemask_pd(_mm256_cmp_pd(ph, t, _CMP_LE_OQ))) << 4;
}

// N > 0: exactly N forms, known at compile time, so that the row loop keeps their constants in
// registers; N = 0: `count` forms.
template <int N>
__attribute__((target(CRYOATLAS_AVX2), always_inline)) inline uint64_t blockAvx2(
    const uint8_t* p, const SimdForm* forms, int count) {
    alignas(32) uint8_t plane[3][64];
    for (int q = 0; q < 4; ++q) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 48 * q));
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 48 * q + 16));
        const __m128i c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 48 * q + 32));
        for (int ch = 0; ch < 3; ++ch) {
            const __m128i* m = reinterpret_cast<const __m128i*>(kShuffles.m[ch]);
            const __m128i v = _mm_or_si128(_mm_or_si128(_mm_shuffle_epi8(a, _mm_load_si128(m)),
                                                        _mm_shuffle_epi8(b, _mm_load_si128(m + 1))),
                                           _mm_shuffle_epi8(c, _mm_load_si128(m + 2)));
            _mm_store_si128(reinterpret_cast<__m128i*>(plane[ch] + 16 * q), v);
        }
    }
    uint64_t bits = 0;
    for (int i = 0; i < (N > 0 ? N : count); ++i) {
        const SimdForm& f = forms[i];
        uint64_t inBox = 0;
        for (int h = 0; h < 2; ++h) {
            __m256i out = _mm256_setzero_si256();
            for (int ch = 0; ch < 3; ++ch) {
                const __m256i v =
                    _mm256_load_si256(reinterpret_cast<const __m256i*>(plane[ch] + 32 * h));
                out = _mm256_or_si256(out, _mm256_subs_epu8(_mm256_set1_epi8(char(f.lo[ch])), v));
                out = _mm256_or_si256(out, _mm256_subs_epu8(v, _mm256_set1_epi8(char(f.hi[ch]))));
            }
            const uint32_t m =
                uint32_t(_mm256_movemask_epi8(_mm256_cmpeq_epi8(out, _mm256_setzero_si256())));
            inBox |= uint64_t(m) << (32 * h);
        }
        inBox &= ~bits;  // voxels already inside an earlier ellipsoid need no evaluation
        if (!inBox) continue;
        const __m256i o0 = _mm256_set1_epi32(f.o[0]), o1 = _mm256_set1_epi32(f.o[1]),
                      o2 = _mm256_set1_epi32(f.o[2]);
        const __m256 tIn = _mm256_set1_ps(f.tIn), tOut = _mm256_set1_ps(f.tOut);
        uint64_t inside = 0;
        for (int g = 0; g < 8; ++g) {
            const uint32_t box8 = uint32_t(inBox >> (8 * g)) & 0xff;
            if (!box8) continue;
            const __m256i r = load8Avx2(plane[0] + 8 * g, o0);
            const __m256i gg = load8Avx2(plane[1] + 8 * g, o1);
            const __m256i bb = load8Avx2(plane[2] + 8 * g, o2);
            const __m256 pf = polyFloatAvx2(f, _mm256_cvtepi32_ps(r), _mm256_cvtepi32_ps(gg),
                                            _mm256_cvtepi32_ps(bb));
            uint32_t in8 = uint32_t(_mm256_movemask_ps(_mm256_cmp_ps(pf, tIn, _CMP_LE_OQ)));
            const uint32_t maybe8 =
                uint32_t(_mm256_movemask_ps(_mm256_cmp_ps(pf, tOut, _CMP_LE_OQ)));
            const uint32_t unsure = maybe8 & ~in8 & box8;
            if (unsure) in8 = (in8 & ~unsure) | (exact8Avx2(f, r, gg, bb) & unsure);
            inside |= uint64_t(in8) << (8 * g);
        }
        bits |= inside & inBox;
    }
    return bits;
}

// The block as a functor whose call carries the kernel's target, so that driveRows, inlined
// into rowsAvx2, inlines the block too.
template <int N>
struct Avx2Block {
    const SimdForm* forms;
    int count;
    __attribute__((target(CRYOATLAS_AVX2))) uint64_t operator()(const uint8_t* p) const {
        return blockAvx2<N>(p, forms, count);
    }
};

template <int N>
__attribute__((target(CRYOATLAS_AVX2))) void rowsAvx2(const RowJob& job, int64_t rb, int64_t re,
                                                      const std::vector<SimdForm>& forms) {
    driveRows(job, rb, re, Avx2Block<N>{forms.data(), int(forms.size())});
}

// ---- AVX-512 (F, BW, VL, DQ, VBMI): planes by two byte permutes each, the box test as mask
// compares on all 64 voxels, the float filter on 16 voxels, the exact form on 8 doubles.

#define CRYOATLAS_AVX512 "avx2,fma,avx512f,avx512bw,avx512vl,avx512dq,avx512vbmi"

__attribute__((target(CRYOATLAS_AVX512))) inline __m512 polyFloatAvx512(const SimdForm& f,
                                                                        __m512 u0, __m512 u1,
                                                                        __m512 u2) {
    const __m512 t0 = _mm512_fmadd_ps(
        _mm512_set1_ps(f.f00), u0,
        _mm512_fmadd_ps(_mm512_set1_ps(f.f01), u1,
                        _mm512_fmadd_ps(_mm512_set1_ps(f.f02), u2, _mm512_set1_ps(f.g0))));
    const __m512 t1 =
        _mm512_fmadd_ps(_mm512_set1_ps(f.f11), u1,
                        _mm512_fmadd_ps(_mm512_set1_ps(f.f12), u2, _mm512_set1_ps(f.g1)));
    const __m512 t2 = _mm512_fmadd_ps(_mm512_set1_ps(f.f22), u2, _mm512_set1_ps(f.g2));
    return _mm512_fmadd_ps(u0, t0, _mm512_fmadd_ps(u1, t1, _mm512_mul_ps(u2, t2)));
}

__attribute__((target(CRYOATLAS_AVX512))) inline __m512d polyAvx512(const SimdForm& f, __m512d u0,
                                                                    __m512d u1, __m512d u2) {
    const __m512d t0 = _mm512_fmadd_pd(
        _mm512_set1_pd(f.c00), u0,
        _mm512_fmadd_pd(_mm512_set1_pd(f.c01), u1,
                        _mm512_fmadd_pd(_mm512_set1_pd(f.c02), u2, _mm512_set1_pd(f.b0))));
    const __m512d t1 =
        _mm512_fmadd_pd(_mm512_set1_pd(f.c11), u1,
                        _mm512_fmadd_pd(_mm512_set1_pd(f.c12), u2, _mm512_set1_pd(f.b1)));
    const __m512d t2 = _mm512_fmadd_pd(_mm512_set1_pd(f.c22), u2, _mm512_set1_pd(f.b2));
    return _mm512_fmadd_pd(u0, t0, _mm512_fmadd_pd(u1, t1, _mm512_mul_pd(u2, t2)));
}

// The exact form on 16 voxels (the filter's fallback).
__attribute__((target(CRYOATLAS_AVX512), noinline)) uint32_t exact16Avx512(const SimdForm& f,
                                                                           __m512i r, __m512i g,
                                                                           __m512i b) {
    const __m512d t = _mm512_set1_pd(f.t);
    const __m512d pl = polyAvx512(f, _mm512_cvtepi32_pd(_mm512_castsi512_si256(r)),
                                  _mm512_cvtepi32_pd(_mm512_castsi512_si256(g)),
                                  _mm512_cvtepi32_pd(_mm512_castsi512_si256(b)));
    const __m512d ph = polyAvx512(f, _mm512_cvtepi32_pd(_mm512_extracti64x4_epi64(r, 1)),
                                  _mm512_cvtepi32_pd(_mm512_extracti64x4_epi64(g, 1)),
                                  _mm512_cvtepi32_pd(_mm512_extracti64x4_epi64(b, 1)));
    return uint32_t(_mm512_cmp_pd_mask(pl, t, _CMP_LE_OQ)) |
           uint32_t(_mm512_cmp_pd_mask(ph, t, _CMP_LE_OQ)) << 8;
}

template <int N>
__attribute__((target(CRYOATLAS_AVX512), always_inline)) inline uint64_t blockAvx512(
    const uint8_t* p, const SimdForm* forms, int count) {
    const __m512i a = _mm512_loadu_si512(p), b = _mm512_loadu_si512(p + 64),
                  c = _mm512_loadu_si512(p + 128);
    __m512i plane[3];
    for (int ch = 0; ch < 3; ++ch) {
        const __m512i lo = _mm512_permutex2var_epi8(a, _mm512_loadu_si512(kPermutes.lo[ch]), b);
        plane[ch] = _mm512_mask_permutexvar_epi8(lo, kPermutes.fromHi[ch],
                                                 _mm512_loadu_si512(kPermutes.hi[ch]), c);
    }
    alignas(64) uint8_t bytes[3][64];
    for (int ch = 0; ch < 3; ++ch) _mm512_store_si512(bytes[ch], plane[ch]);
    uint64_t bits = 0;
    for (int i = 0; i < (N > 0 ? N : count); ++i) {
        const SimdForm& f = forms[i];
        __mmask64 inBox = ~bits;  // voxels already inside need no evaluation
        for (int ch = 0; ch < 3; ++ch) {
            inBox = _mm512_mask_cmp_epu8_mask(inBox, plane[ch], _mm512_set1_epi8(char(f.lo[ch])),
                                              _MM_CMPINT_NLT);
            inBox = _mm512_mask_cmp_epu8_mask(inBox, plane[ch], _mm512_set1_epi8(char(f.hi[ch])),
                                              _MM_CMPINT_LE);
        }
        if (!inBox) continue;
        const __m512i o0 = _mm512_set1_epi32(f.o[0]), o1 = _mm512_set1_epi32(f.o[1]),
                      o2 = _mm512_set1_epi32(f.o[2]);
        const __m512 tIn = _mm512_set1_ps(f.tIn), tOut = _mm512_set1_ps(f.tOut);
        uint64_t inside = 0;
        for (int g = 0; g < 4; ++g) {
            const uint32_t box16 = uint32_t(uint64_t(inBox) >> (16 * g)) & 0xffff;
            if (!box16) continue;
            auto plane16 = [&](int ch) {
                return _mm_load_si128(reinterpret_cast<const __m128i*>(bytes[ch] + 16 * g));
            };
            const __m512i r = _mm512_sub_epi32(_mm512_cvtepu8_epi32(plane16(0)), o0);
            const __m512i gg = _mm512_sub_epi32(_mm512_cvtepu8_epi32(plane16(1)), o1);
            const __m512i bb = _mm512_sub_epi32(_mm512_cvtepu8_epi32(plane16(2)), o2);
            const __m512 pf = polyFloatAvx512(f, _mm512_cvtepi32_ps(r), _mm512_cvtepi32_ps(gg),
                                              _mm512_cvtepi32_ps(bb));
            uint32_t in16 = uint32_t(_mm512_cmp_ps_mask(pf, tIn, _CMP_LE_OQ));
            const uint32_t maybe16 = uint32_t(_mm512_cmp_ps_mask(pf, tOut, _CMP_LE_OQ));
            const uint32_t unsure = maybe16 & ~in16 & box16;
            if (unsure) in16 = (in16 & ~unsure) | (exact16Avx512(f, r, gg, bb) & unsure);
            inside |= uint64_t(in16) << (16 * g);
        }
        bits |= inside & uint64_t(inBox);
    }
    return bits;
}

// The block as a functor whose call carries the kernel's target, so that driveRows, inlined
// into rowsAvx512, inlines the block too.
template <int N>
struct Avx512Block {
    const SimdForm* forms;
    int count;
    __attribute__((target(CRYOATLAS_AVX512))) uint64_t operator()(const uint8_t* p) const {
        return blockAvx512<N>(p, forms, count);
    }
};

template <int N>
__attribute__((target(CRYOATLAS_AVX512))) void rowsAvx512(const RowJob& job, int64_t rb, int64_t re,
                                                          const std::vector<SimdForm>& forms) {
    driveRows(job, rb, re, Avx512Block<N>{forms.data(), int(forms.size())});
}

#pragma GCC diagnostic pop

#endif  // CRYOATLAS_X86_KERNELS

std::vector<LatticeForm> nonEmptyForms(const EllipsoidSet& set) {
    std::vector<LatticeForm> forms;
    for (const Ellipsoid& e : set.ellipsoids)
        if (!e.lattice().empty()) forms.push_back(e.lattice());
    return forms;
}

}  // namespace

namespace detail {

Mask classifyDirect(const Volume<Rgb8>& volume, const EllipsoidSet& set, DirectKernel kernel,
                    const std::optional<VoxelBox>& region, bool threaded) {
    const auto supported = supportedDirectKernels();
    if (std::find(supported.begin(), supported.end(), kernel) == supported.end())
        throw UsageError("classify: this CPU cannot run the " +
                         std::string(directKernelName(kernel)) + " kernel");
    const std::vector<LatticeForm> forms = nonEmptyForms(set);
    if (forms.empty()) {
        resolveRegion(region, volume.dims());  // still reject a bad region
        return Mask(volume.dims(), volume.geometry());
    }
    switch (kernel) {
#ifdef CRYOATLAS_X86_KERNELS
        case DirectKernel::Avx2: {
            const auto simd = simdForms(forms);
            return runRows(volume, region, threaded, [&](const RowJob& j, int64_t b, int64_t e) {
                if (simd.size() == 1)
                    rowsAvx2<1>(j, b, e, simd);
                else if (simd.size() == 2)
                    rowsAvx2<2>(j, b, e, simd);
                else
                    rowsAvx2<0>(j, b, e, simd);
            });
        }
        case DirectKernel::Avx512: {
            const auto simd = simdForms(forms);
            return runRows(volume, region, threaded, [&](const RowJob& j, int64_t b, int64_t e) {
                if (simd.size() == 1)
                    rowsAvx512<1>(j, b, e, simd);
                else if (simd.size() == 2)
                    rowsAvx512<2>(j, b, e, simd);
                else
                    rowsAvx512<0>(j, b, e, simd);
            });
        }
#endif
        default:
            return runRows(volume, region, threaded, [&](const RowJob& j, int64_t b, int64_t e) {
                rowsPortable(j, b, e, forms);
            });
    }
}

}  // namespace detail

namespace {

// The cost model behind Auto, in nanoseconds on 2 threads, from bench/classify on the
// 512x512x250 phantom (see the header): direct costs base + perEllipsoid * n per voxel; the
// table costs a flat lookup per voxel plus its build.
struct DirectCost {
    double base, perEllipsoid;
};

DirectCost directCost(detail::DirectKernel kernel) {
    switch (kernel) {
        case detail::DirectKernel::Avx512:
            return {kCostAvx512Base, kCostAvx512PerEllipsoid};
        case detail::DirectKernel::Avx2:
            return {kCostAvx2Base, kCostAvx2PerEllipsoid};
        case detail::DirectKernel::Portable:
            break;
    }
    return {kCostPortableBase, kCostPortablePerEllipsoid};
}

}  // namespace

ClassifyMethod chooseClassifyMethod(const EllipsoidSet& set, int64_t voxels) {
    if (set.empty()) return ClassifyMethod::Direct;
    const double n = double(set.size()), v = double(std::max<int64_t>(voxels, 0));
    const DirectCost d = directCost(detail::bestDirectKernel());
    const double direct = v * (d.base + d.perEllipsoid * n);
    const double table = v * kCostTableLookup + kCostTableBuild + kCostTableBuildPerEllipsoid * n;
    return direct <= table ? ClassifyMethod::Direct : ClassifyMethod::Table;
}

Mask classify(const Volume<Rgb8>& volume, const ColourTable& table,
              const std::optional<VoxelBox>& region, bool threaded) {
    const uint64_t* words = table.words();
    return runRows(volume, region, threaded,
                   [words](const RowJob& j, int64_t b, int64_t e) { rowsTable(j, b, e, words); });
}

Mask classify(const Volume<Rgb8>& volume, const EllipsoidSet& set, ClassifyMethod method,
              const std::optional<VoxelBox>& region, bool threaded) {
    const VoxelBox box = resolveRegion(region, volume.dims());
    if (method == ClassifyMethod::Auto) method = chooseClassifyMethod(set, box.voxelCount());
    if (method == ClassifyMethod::Table)
        return classify(volume, ColourTable(set, threaded), box, threaded);
    return detail::classifyDirect(volume, set, detail::bestDirectKernel(), box, threaded);
}

}  // namespace cryoatlas::segment
