// Colour classification: the bit table and the direct kernels; see colour_classifier.h.
#include "segment/colour_classifier.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "atlas/core/bit_count.h"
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

int64_t ColourTable::count() const { return countBits(mWords.data(), mWords.size()); }

// ---- Row driver shared by the kernels ----

namespace {

struct RowJob {
    const Volume<Rgb8>* volume;
    Mask* mask;
    VoxelBox box;
    int64_t ny;
};

// A block may read up to kWordSlack bytes before and after its word's 192 bytes (the AVX2
// kernel reads 8 voxels as one 32-byte load that starts 4 bytes before them).
constexpr int64_t kWordSlack = 4;

// Calls block(rgb192) -> bits for each 64-voxel word of rows [rb, re) of the job and stores the
// word. A full word is read in place unless its slack would leave the volume's buffer; such
// words and partial ones (the region's x ends) are copied into a zero-padded buffer, and the
// result is masked to the word's voxels.
template <typename Block>
inline void driveRows(const RowJob& job, int64_t rb, int64_t re, Block&& block) {
    alignas(64) uint8_t buf[64 + 192 + 64];
    uint8_t* const bufWord = buf + 64;
    const int64_t x0 = job.box.begin[0], x1 = job.box.end[0];
    const uint8_t* const first = reinterpret_cast<const uint8_t*>(job.volume->data());
    const uint8_t* const last = first + 3 * job.volume->size();
    for (int64_t r = rb; r < re; ++r) {
        const int64_t y = job.box.begin[1] + r % job.ny, z = job.box.begin[2] + r / job.ny;
        const Rgb8* src = &(*job.volume)(0, y, z);
        uint64_t* dst = job.mask->row(y, z);
        // The mask is not zero-filled (runRows): the words outside the region's are zero.
        std::fill(dst, dst + (x0 >> 6), uint64_t(0));
        std::fill(dst + ((x1 - 1) >> 6) + 1, dst + job.mask->wordsPerRow(), uint64_t(0));
        for (int64_t w = x0 >> 6; w <= (x1 - 1) >> 6; ++w) {
            // Each of the word's 3 cache lines, 2 KiB (about 10 words) ahead. On one thread of
            // a Zen 3 EPYC this was measured faster than no prefetch and than the former single
            // line per word 4 KiB ahead (which was slower than none there). A prefetch past the
            // buffer never faults; the address is formed as an integer so no out-of-range
            // pointer exists.
            const uintptr_t ahead = reinterpret_cast<uintptr_t>(src + w * 64) + 2048;
            for (int line = 0; line < 3; ++line)
                __builtin_prefetch(reinterpret_cast<const void*>(ahead + 64 * line));
            const int64_t xs = std::max(x0, w * 64), xe = std::min(x1, w * 64 + 64);
            const uint8_t* p = reinterpret_cast<const uint8_t*>(src + w * 64);
            if (xe - xs == 64 && p - first >= kWordSlack && last - (p + 192) >= kWordSlack) {
                dst[w] = block(p);
                continue;
            }
            std::memset(buf, 0, sizeof(buf));
            const int64_t off = xs - w * 64, n = xe - xs;
            std::memcpy(bufWord + 3 * off, src + xs, size_t(3 * n));
            const uint64_t bits = n == 64 ? ~uint64_t(0) : ((uint64_t(1) << n) - 1);
            dst[w] = block(bufWord) & (bits << off);
        }
    }
}

// The mask is allocated without a fill: every word is written here, in the threaded loops
// (region rows by the kernels and driveRows, the other rows zeroed), so that neither the fill
// nor the first-touch page faults of a fresh mask run on one thread.
template <typename RowsFn>
Mask runRows(const Volume<Rgb8>& volume, const std::optional<VoxelBox>& region, bool threaded,
             RowsFn&& rows) {
    const VoxelBox box = resolveRegion(region, volume.dims());
    if (box.empty()) return Mask(volume.dims(), volume.geometry());
    Mask mask = Mask::uninitialised(volume.dims(), volume.geometry());
    const Dims& d = volume.dims();
    // About 64 Ki voxels (192 KiB of colour) per chunk: 4 chunks per 512 x 512 slice, so that 2
    // threads share even one slice, and about 1000 on the 512 x 512 x 250 phantom, few enough
    // that scheduling them costs little.
    const int64_t grain = std::max<int64_t>(1, 65536 / (box.end[0] - box.begin[0]));
    if (box.begin[1] > 0 || box.end[1] < d[1] || box.begin[2] > 0 || box.end[2] < d[2]) {
        const int64_t rowWords = mask.wordsPerRow();
        parallelChunks(
            0, d[1] * d[2], std::max<int64_t>(1, 65536 / std::max<int64_t>(1, d[0])),
            [&](int64_t rb, int64_t re) {
                for (int64_t r = rb; r < re; ++r) {
                    const int64_t y = r % d[1], z = r / d[1];
                    if (y < box.begin[1] || y >= box.end[1] || z < box.begin[2] || z >= box.end[2])
                        std::fill_n(mask.row(y, z), rowWords, uint64_t(0));
                }
            },
            threaded);
    }
    const RowJob job{&volume, &mask, box, box.end[1] - box.begin[1]};
    const int64_t nrows = job.ny * (box.end[2] - box.begin[2]);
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

// Per-ellipsoid constants: box bytes, origin, the coefficients as exact doubles (u = x - o), and
// as floats for a filter written in x itself (h, k, hIn, hOut), which saves the origin
// subtraction per voxel: P(x - o) = Q(x) + k . x + P(-o) exactly, where Q has the same quadratic
// coefficients and k_i = b_i - 2 c_ii o_i - sum_{j != i} c_ij o_j (exact in 128-bit integers), so
// x is inside iff Q(x) + k . x <= T - P(-o). The float form differs from the exact one by at most
// ((1 + 2^-24)^6 - 1) * sum |terms| (one rounding per coefficient, at most five more per term in
// the Horner scheme) < 2^-21 * bound, bound = the terms' sum of |c| x_i x_j and |k| x_i at the
// box's largest x (0 <= x <= hi). So P_f <= hIn means inside and P_f > hOut means outside, with
// hIn, hOut = T - P(-o) -+ 2^-20 bound rounded outward; the rare voxels in between are decided by
// the exact double form. On the phantom 1.7e-4 and 6.4e-4 of the evaluated voxels of its two
// largest objects' ellipsoids are left to the exact form (against 2.6e-5 and 1.2e-4 for a filter
// in u, whose bound is taken at the box's extreme |u|), which costs far less than the three
// subtractions per group of voxels that it saves. Both SIMD kernels use it.
struct SimdForm {
    uint8_t lo[3], hi[3];
    int32_t o[3];
    double c00, c11, c22, c01, c02, c12, b0, b1, b2, t;
    float h00, h11, h22, h01, h02, h12, k0, k1, k2, hIn, hOut;  // in x, not u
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

// The filter form in x (see SimdForm). |c_ij| < 2^52 and o_i <= 255, so every product below
// is under 2^70 and 128-bit integers hold the coefficients and P(-o) exactly.
void setFormInX(const LatticeForm& f, SimdForm& s) {
    __extension__ typedef __int128 Int128;
    const Int128 o0 = f.origin[0], o1 = f.origin[1], o2 = f.origin[2];
    const Int128 c00 = f.c00, c11 = f.c11, c22 = f.c22, c01 = f.c01, c02 = f.c02, c12 = f.c12;
    const Int128 k0 = f.b0 - 2 * c00 * o0 - c01 * o1 - c02 * o2;
    const Int128 k1 = f.b1 - 2 * c11 * o1 - c01 * o0 - c12 * o2;
    const Int128 k2 = f.b2 - 2 * c22 * o2 - c02 * o0 - c12 * o1;
    const Int128 atMinusO = c00 * o0 * o0 + c11 * o1 * o1 + c22 * o2 * o2 + c01 * o0 * o1 +
                            c02 * o0 * o2 + c12 * o1 * o2 - f.b0 * o0 - f.b1 * o1 - f.b2 * o2;
    const Int128 t = f.threshold - atMinusO;
    s.h00 = float(f.c00);
    s.h11 = float(f.c11);
    s.h22 = float(f.c22);
    s.h01 = float(f.c01);
    s.h02 = float(f.c02);
    s.h12 = float(f.c12);
    s.k0 = float(static_cast<long double>(k0));
    s.k1 = float(static_cast<long double>(k1));
    s.k2 = float(static_cast<long double>(k2));
    // In long double (64-bit mantissa): each conversion and operation is within a relative
    // 2^-63, covered by the 2^-40 slack; the margin proper is 2^-20 of the bound (SimdForm).
    auto mag = [](Int128 v) { return std::fabs(static_cast<long double>(v)); };
    const long double x0 = f.hi[0], x1 = f.hi[1], x2 = f.hi[2];
    const long double bound = mag(c00) * x0 * x0 + mag(c11) * x1 * x1 + mag(c22) * x2 * x2 +
                              mag(c01) * x0 * x1 + mag(c02) * x0 * x2 + mag(c12) * x1 * x2 +
                              mag(k0) * x0 + mag(k1) * x1 + mag(k2) * x2;
    const long double tl = static_cast<long double>(t);
    const long double margin =
        std::ldexp(bound, -20) + std::ldexp(std::fabs(tl) + bound, -40) + 1.0L;
    s.hIn = floatBelow(double(tl - margin));
    s.hOut = floatAbove(double(tl + margin));
}

std::vector<SimdForm> simdForms(const std::vector<LatticeForm>& forms) {
    std::vector<SimdForm> out;
    for (const LatticeForm& f : forms) {
        SimdForm s{};
        for (int i = 0; i < 3; ++i) {
            s.lo[i] = uint8_t(f.lo[i]);
            s.hi[i] = uint8_t(f.hi[i]);
            s.o[i] = f.origin[i];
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
        setFormInX(f, s);
        out.push_back(s);
    }
    return out;
}

// Deinterleaving 16 voxels (48 bytes, as three 16-byte vectors a, b, c) into channel planes:
// byte k of the 48 is channel k % 3, so position j of a, b and c holds channels j % 3,
// (j + 1) % 3 and (j + 2) % 3. Each channel therefore takes every position from exactly one of
// the three (two byte blends), and one pshufb puts its 16 bytes in voxel order: 3 operations
// per channel instead of 3 shuffles and 2 ors. Both 128-bit lanes use the same masks.
struct Deinterleave {
    int8_t fromB[3][32], fromC[3][32], order[3][32];
};
constexpr Deinterleave makeDeinterleave() {
    Deinterleave d{};
    for (int ch = 0; ch < 3; ++ch)
        for (int j = 0; j < 16; ++j) {
            const int k = j % 3 == ch ? j : (j + 1) % 3 == ch ? 16 + j : 32 + j;
            for (int lane = 0; lane < 2; ++lane) {
                d.fromB[ch][16 * lane + j] = int8_t(k >= 16 && k < 32 ? -128 : 0);
                d.fromC[ch][16 * lane + j] = int8_t(k >= 32 ? -128 : 0);
                d.order[ch][16 * lane + k / 3] = int8_t(j);
            }
        }
    return d;
}
alignas(32) constexpr Deinterleave kDeinterleave = makeDeinterleave();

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

// The AVX2 kernel's constants per ellipsoid, broadcast once per classification rather than per
// word: the box test's lo and hi - lo bytes, and the filter form in x (SimdForm::h, k, hIn,
// hOut). The row loop then reads them as memory operands; with them as broadcasts in the loop,
// GCC re-broadcast most of them for every word.
struct alignas(32) Avx2Form {
    __m256i lo[3], range[3];
    __m256 h00, h01, h02, k0, h11, h12, k1, h22, k2, hIn, hOut;
    const SimdForm* form;  // the exact form, for the voxels the filter cannot decide
};

__attribute__((target(CRYOATLAS_AVX2))) std::vector<Avx2Form> avx2Forms(
    const std::vector<SimdForm>& forms) {
    std::vector<Avx2Form> out(forms.size());
    for (size_t i = 0; i < forms.size(); ++i) {
        const SimdForm& f = forms[i];
        Avx2Form& a = out[i];
        for (int ch = 0; ch < 3; ++ch) {
            a.lo[ch] = _mm256_set1_epi8(char(f.lo[ch]));
            a.range[ch] = _mm256_set1_epi8(char(f.hi[ch] - f.lo[ch]));
        }
        a.h00 = _mm256_set1_ps(f.h00);
        a.h01 = _mm256_set1_ps(f.h01);
        a.h02 = _mm256_set1_ps(f.h02);
        a.k0 = _mm256_set1_ps(f.k0);
        a.h11 = _mm256_set1_ps(f.h11);
        a.h12 = _mm256_set1_ps(f.h12);
        a.k1 = _mm256_set1_ps(f.k1);
        a.h22 = _mm256_set1_ps(f.h22);
        a.k2 = _mm256_set1_ps(f.k2);
        a.hIn = _mm256_set1_ps(f.hIn);
        a.hOut = _mm256_set1_ps(f.hOut);
        a.form = &f;
    }
    return out;
}

// The filter form in x, Horner as for u.
__attribute__((target(CRYOATLAS_AVX2), always_inline)) inline __m256 polyFloatAvx2(
    const Avx2Form& f, __m256 x0, __m256 x1, __m256 x2) {
    const __m256 t0 =
        _mm256_fmadd_ps(f.h00, x0, _mm256_fmadd_ps(f.h01, x1, _mm256_fmadd_ps(f.h02, x2, f.k0)));
    const __m256 t1 = _mm256_fmadd_ps(f.h11, x1, _mm256_fmadd_ps(f.h12, x2, f.k1));
    const __m256 t2 = _mm256_fmadd_ps(f.h22, x2, f.k2);
    return _mm256_fmadd_ps(x0, t0, _mm256_fmadd_ps(x1, t1, _mm256_mul_ps(x2, t2)));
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

// Byte shuffles that take channel ch of 8 voxels, as int32, from one unaligned 32-byte load
// that starts 4 bytes before them: lane 0 then holds voxels 0-3 at bytes 4-15 and lane 1
// voxels 4-7 at bytes 0-11, so no lane-crossing shuffle is needed and the lanes are in voxel
// order.
struct Gather8 {
    int8_t m[3][32];
};
constexpr Gather8 makeGather8() {
    Gather8 g{};
    for (int ch = 0; ch < 3; ++ch)
        for (int lane = 0; lane < 2; ++lane)
            for (int j = 0; j < 4; ++j)
                for (int k = 0; k < 4; ++k)
                    g.m[ch][16 * lane + 4 * j + k] =
                        k == 0 ? int8_t((lane ? 0 : 4) + 3 * j + ch) : int8_t(-128);
    return g;
}
alignas(32) constexpr Gather8 kGather8 = makeGather8();

// Voxels 8 g .. 8 g + 7 of a word, as int32 per channel (reads bytes 24 g - 4 .. 24 g + 27: the
// word's slack, see kWordSlack).
__attribute__((target(CRYOATLAS_AVX2), always_inline)) inline void load8Avx2(const uint8_t* p,
                                                                             int g,
                                                                             __m256i x[3]) {
    const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 24 * g - 4));
    for (int ch = 0; ch < 3; ++ch)
        x[ch] = _mm256_shuffle_epi8(
            v, _mm256_load_si256(reinterpret_cast<const __m256i*>(kGather8.m[ch])));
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

// Two unaligned 16-byte loads as the low and high lanes of one vector.
__attribute__((target(CRYOATLAS_AVX2), always_inline)) inline __m256i loadLanesAvx2(
    const uint8_t* lo, const uint8_t* hi) {
    return _mm256_inserti128_si256(
        _mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(lo))),
        _mm_loadu_si128(reinterpret_cast<const __m128i*>(hi)), 1);
}

// The channel planes of 32 voxels (96 bytes at p), in registers: lane 0 holds voxels 0-15,
// lane 1 voxels 16-31 (see Deinterleave).
__attribute__((target(CRYOATLAS_AVX2), always_inline)) inline void planes32Avx2(const uint8_t* p,
                                                                                __m256i plane[3]) {
    const __m256i a = loadLanesAvx2(p, p + 48), b = loadLanesAvx2(p + 16, p + 64),
                  c = loadLanesAvx2(p + 32, p + 80);
    for (int ch = 0; ch < 3; ++ch) {
        const __m256i fromB =
            _mm256_load_si256(reinterpret_cast<const __m256i*>(kDeinterleave.fromB[ch]));
        const __m256i fromC =
            _mm256_load_si256(reinterpret_cast<const __m256i*>(kDeinterleave.fromC[ch]));
        const __m256i order =
            _mm256_load_si256(reinterpret_cast<const __m256i*>(kDeinterleave.order[ch]));
        plane[ch] = _mm256_shuffle_epi8(
            _mm256_blendv_epi8(_mm256_blendv_epi8(a, b, fromB), c, fromC), order);
    }
}

// N > 0: exactly N forms, known at compile time, so that the row loop keeps their constants in
// registers; N = 0: `count` forms. The box test runs on the channel planes of the word (kept in
// registers); the float filter reads its voxels straight from the interleaved bytes, 16 at a
// time as two independent groups of 8 (two dependency chains in flight), and skips 16-voxel
// runs with no voxel in the box. The voxels the filter cannot decide are redone exactly after
// the loop (they are rare, so the loop itself has no data-dependent branch on them).
template <int N>
__attribute__((target(CRYOATLAS_AVX2), always_inline)) inline uint64_t blockAvx2(
    const uint8_t* p, const Avx2Form* forms, int count) {
    __m256i plane[2][3];
    planes32Avx2(p, plane[0]);
    planes32Avx2(p + 96, plane[1]);
    uint64_t bits = 0;
    for (int i = 0; i < (N > 0 ? N : count); ++i) {
        const Avx2Form& f = forms[i];
        // v in [lo, hi] iff (v - lo) mod 256 <= hi - lo: one wrapping and one saturating
        // subtract per channel.
        uint64_t inBox = 0;
        for (int h = 0; h < 2; ++h) {
            __m256i out = _mm256_setzero_si256();
            for (int ch = 0; ch < 3; ++ch)
                out = _mm256_or_si256(
                    out, _mm256_subs_epu8(_mm256_sub_epi8(plane[h][ch], f.lo[ch]), f.range[ch]));
            inBox |= uint64_t(uint32_t(_mm256_movemask_epi8(
                         _mm256_cmpeq_epi8(out, _mm256_setzero_si256()))))
                     << (32 * h);
        }
        inBox &= ~bits;  // voxels already inside an earlier ellipsoid need no evaluation
        if (!inBox) continue;
        uint64_t in = 0, maybe = 0;
        for (int g = 0; g < 8; g += 2) {
            if (!((inBox >> (8 * g)) & 0xffff)) continue;
            __m256i x[2][3];
            __m256 pf[2];
            for (int k = 0; k < 2; ++k) load8Avx2(p, g + k, x[k]);
            for (int k = 0; k < 2; ++k)
                pf[k] = polyFloatAvx2(f, _mm256_cvtepi32_ps(x[k][0]), _mm256_cvtepi32_ps(x[k][1]),
                                      _mm256_cvtepi32_ps(x[k][2]));
            for (int k = 0; k < 2; ++k) {
                in |= uint64_t(uint32_t(_mm256_movemask_ps(_mm256_cmp_ps(pf[k], f.hIn, _CMP_LE_OQ))))
                      << (8 * (g + k));
                maybe |= uint64_t(uint32_t(
                             _mm256_movemask_ps(_mm256_cmp_ps(pf[k], f.hOut, _CMP_LE_OQ))))
                         << (8 * (g + k));
            }
        }
        for (uint64_t unsure = maybe & ~in & inBox; unsure;) {
            const int g = std::countr_zero(unsure) / 8;
            const uint64_t m = (uint64_t(0xff) << (8 * g)) & unsure;
            const SimdForm& e = *f.form;
            __m256i x[3];
            load8Avx2(p, g, x);
            const uint32_t exact =
                exact8Avx2(e, _mm256_sub_epi32(x[0], _mm256_set1_epi32(e.o[0])),
                           _mm256_sub_epi32(x[1], _mm256_set1_epi32(e.o[1])),
                           _mm256_sub_epi32(x[2], _mm256_set1_epi32(e.o[2])));
            in = (in & ~m) | ((uint64_t(exact) << (8 * g)) & m);
            unsure &= ~m;
        }
        bits |= in & inBox;
    }
    return bits;
}

// The block as a functor whose call carries the kernel's target; rowsAvx2 is flattened so that
// driveRows and the block are inlined into it (without flatten GCC kept the block an
// out-of-line call per word, reloading every constant).
template <int N>
struct Avx2Block {
    const Avx2Form* forms;
    int count;
    __attribute__((target(CRYOATLAS_AVX2))) uint64_t operator()(const uint8_t* p) const {
        return blockAvx2<N>(p, forms, count);
    }
};

template <int N>
__attribute__((target(CRYOATLAS_AVX2), flatten)) void rowsAvx2(const RowJob& job, int64_t rb,
                                                               int64_t re,
                                                               const std::vector<Avx2Form>& forms) {
    driveRows(job, rb, re, Avx2Block<N>{forms.data(), int(forms.size())});
}

// ---- AVX-512 (F, BW, VL, DQ, VBMI): planes by two byte permutes each, the box test as mask
// compares on all 64 voxels, the float filter on 16 voxels, the exact form on 8 doubles.

#define CRYOATLAS_AVX512 "avx2,fma,avx512f,avx512bw,avx512vl,avx512dq,avx512vbmi"

// The filter form in x (SimdForm::h, k), Horner as for u, on 16 voxels.
__attribute__((target(CRYOATLAS_AVX512), always_inline)) inline __m512 polyFloatAvx512(
    const SimdForm& f, __m512 x0, __m512 x1, __m512 x2) {
    const __m512 t0 = _mm512_fmadd_ps(
        _mm512_set1_ps(f.h00), x0,
        _mm512_fmadd_ps(_mm512_set1_ps(f.h01), x1,
                        _mm512_fmadd_ps(_mm512_set1_ps(f.h02), x2, _mm512_set1_ps(f.k0))));
    const __m512 t1 =
        _mm512_fmadd_ps(_mm512_set1_ps(f.h11), x1,
                        _mm512_fmadd_ps(_mm512_set1_ps(f.h12), x2, _mm512_set1_ps(f.k1)));
    const __m512 t2 = _mm512_fmadd_ps(_mm512_set1_ps(f.h22), x2, _mm512_set1_ps(f.k2));
    return _mm512_fmadd_ps(x0, t0, _mm512_fmadd_ps(x1, t1, _mm512_mul_ps(x2, t2)));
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

// The exact form on the 16 voxels of group g of a word's planes (the filter's fallback), in
// u = x - o.
__attribute__((target(CRYOATLAS_AVX512), noinline)) uint32_t exact16Avx512(
    const SimdForm& f, const uint8_t (*planes)[64], int g) {
    __m512i u[3];
    for (int ch = 0; ch < 3; ++ch)
        u[ch] = _mm512_sub_epi32(
            _mm512_cvtepu8_epi32(
                _mm_load_si128(reinterpret_cast<const __m128i*>(planes[ch] + 16 * g))),
            _mm512_set1_epi32(f.o[ch]));
    const __m512d t = _mm512_set1_pd(f.t);
    const __m512d pl = polyAvx512(f, _mm512_cvtepi32_pd(_mm512_castsi512_si256(u[0])),
                                  _mm512_cvtepi32_pd(_mm512_castsi512_si256(u[1])),
                                  _mm512_cvtepi32_pd(_mm512_castsi512_si256(u[2])));
    const __m512d ph = polyAvx512(f, _mm512_cvtepi32_pd(_mm512_extracti64x4_epi64(u[0], 1)),
                                  _mm512_cvtepi32_pd(_mm512_extracti64x4_epi64(u[1], 1)),
                                  _mm512_cvtepi32_pd(_mm512_extracti64x4_epi64(u[2], 1)));
    return uint32_t(_mm512_cmp_pd_mask(pl, t, _CMP_LE_OQ)) |
           uint32_t(_mm512_cmp_pd_mask(ph, t, _CMP_LE_OQ)) << 8;
}

// The AVX-512 kernel's byte constants per ellipsoid, made once per classification: the box
// test's lo and hi - lo in every byte, read by the compares as memory operands (without them
// GCC re-derived hi - lo and re-broadcast both for every word). The filter's float constants
// are read from the form as embedded broadcasts.
struct alignas(64) Avx512Form {
    __m512i lo[3], range[3];
    const SimdForm* form;
};

__attribute__((target(CRYOATLAS_AVX512))) std::vector<Avx512Form> avx512Forms(
    const std::vector<SimdForm>& forms) {
    std::vector<Avx512Form> out(forms.size());
    for (size_t i = 0; i < forms.size(); ++i) {
        for (int ch = 0; ch < 3; ++ch) {
            out[i].lo[ch] = _mm512_set1_epi8(char(forms[i].lo[ch]));
            out[i].range[ch] = _mm512_set1_epi8(char(forms[i].hi[ch] - forms[i].lo[ch]));
        }
        out[i].form = &forms[i];
    }
    return out;
}

// The box test runs on all 64 voxels of each form at once; the filter on the groups of 16 with
// a voxel in the box, in x itself (as the AVX2 kernel), so a group costs its widening,
// conversion, polynomial and two compares, with no origin subtraction. Profiling the 2-form
// loop showed it bound by latency, not arithmetic: the former box test was one chain of six
// dependent masked compares per form, the second form's branches waited for the first form's
// result, and the exact fallback was a call inside the group loop; each word then held the
// reorder buffer for that long. Caching a group's floats for the second form made it slower
// (the cache was spilled), as did widening by byte permutes from the plane registers instead of
// loads of the stored planes, and evaluating two groups at a time.
template <int N>
__attribute__((target(CRYOATLAS_AVX512), always_inline)) inline uint64_t blockAvx512(
    const uint8_t* p, const Avx512Form* forms, int count) {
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
        const Avx512Form& box = forms[i];
        const SimdForm& f = *box.form;
        // v in [lo, hi] iff (v - lo) mod 256 <= hi - lo: the three channels' tests are
        // independent, so they do not form one chain of six dependent compares.
        __mmask64 inChannel[3];
        for (int ch = 0; ch < 3; ++ch)
            inChannel[ch] = _mm512_cmp_epu8_mask(_mm512_sub_epi8(plane[ch], box.lo[ch]),
                                                 box.range[ch], _MM_CMPINT_LE);
        // With many forms, voxels already inside an earlier form are left out of the later
        // forms' evaluations. With one or two they are not: the second form's branches would
        // then wait for the first form's result, which cost more (2 forms, 1 thread: 5.0
        // against 4.4 Gvox/s) than the evaluations it saves (with 4 and 8 forms it is the
        // other way round: 2.5 against 2.1 and 1.9 against 1.5).
        const uint64_t inBox = uint64_t(inChannel[0]) & uint64_t(inChannel[1]) &
                               uint64_t(inChannel[2]) & (N > 0 ? ~uint64_t(0) : ~bits);
        if (!inBox) continue;
        const __m512 hIn = _mm512_set1_ps(f.hIn), hOut = _mm512_set1_ps(f.hOut);
        uint64_t inside = 0, unsure = 0;
        for (int g = 0; g < 4; ++g) {
            const uint32_t box16 = uint32_t(inBox >> (16 * g)) & 0xffff;
            if (!box16) continue;
            __m512 x[3];
            for (int ch = 0; ch < 3; ++ch)
                x[ch] = _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(
                    _mm_load_si128(reinterpret_cast<const __m128i*>(bytes[ch] + 16 * g))));
            const __m512 pf = polyFloatAvx512(f, x[0], x[1], x[2]);
            inside |= uint64_t(uint32_t(_mm512_cmp_ps_mask(pf, hIn, _CMP_LE_OQ))) << (16 * g);
            unsure |= uint64_t(uint32_t(_mm512_cmp_ps_mask(pf, hOut, _CMP_LE_OQ))) << (16 * g);
        }
        // The voxels the filter cannot decide, redone exactly after the loop (they are rare, so
        // the loop itself has no call and no data-dependent branch on them).
        for (unsure &= ~inside & inBox; unsure;) {
            const int g = std::countr_zero(unsure) / 16;
            const uint64_t m = (uint64_t(0xffff) << (16 * g)) & unsure;
            inside = (inside & ~m) | ((uint64_t(exact16Avx512(f, bytes, g)) << (16 * g)) & m);
            unsure &= ~m;
        }
        bits |= inside & inBox;
    }
    return bits;
}

// The block as a functor whose call carries the kernel's target, so that driveRows, inlined
// into rowsAvx512, inlines the block too.
template <int N>
struct Avx512Block {
    const Avx512Form* forms;
    int count;
    __attribute__((target(CRYOATLAS_AVX512))) uint64_t operator()(const uint8_t* p) const {
        return blockAvx512<N>(p, forms, count);
    }
};

template <int N>
__attribute__((target(CRYOATLAS_AVX512), flatten)) void rowsAvx512(const RowJob& job, int64_t rb, int64_t re,
                                                          const std::vector<Avx512Form>& forms) {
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
            const auto avx2 = avx2Forms(simd);
            return runRows(volume, region, threaded, [&](const RowJob& j, int64_t b, int64_t e) {
                if (avx2.size() == 1)
                    rowsAvx2<1>(j, b, e, avx2);
                else if (avx2.size() == 2)
                    rowsAvx2<2>(j, b, e, avx2);
                else
                    rowsAvx2<0>(j, b, e, avx2);
            });
        }
        case DirectKernel::Avx512: {
            const auto simd = simdForms(forms);
            const auto avx512 = avx512Forms(simd);
            return runRows(volume, region, threaded, [&](const RowJob& j, int64_t b, int64_t e) {
                if (avx512.size() == 1)
                    rowsAvx512<1>(j, b, e, avx512);
                else if (avx512.size() == 2)
                    rowsAvx512<2>(j, b, e, avx512);
                else
                    rowsAvx512<0>(j, b, e, avx512);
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
