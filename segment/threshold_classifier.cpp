// Threshold classification; see threshold_classifier.h.
#include "segment/threshold_classifier.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "atlas/core/error.h"
#include "atlas/core/text.h"
#include "atlas/core/parallel.h"

namespace cryoatlas::segment {

namespace {

// Packs 64 flags (bytes 0 or 1) into a word, bit i = flags[i]: per 8 bytes, one multiply moves
// byte i to bit 56 + i with no carries.
inline uint64_t packFlags(const uint8_t* flags) {
    uint64_t word = 0;
    for (int j = 0; j < 8; ++j) {
        uint64_t chunk;
        std::memcpy(&chunk, flags + 8 * j, 8);
        word |= ((chunk * 0x0102040810204080ull) >> 56) << (8 * j);
    }
    return word;
}

// Calls inside(value) for every voxel of the region and writes the mask a word at a time.
template <typename T, typename Inside>
Mask classifyRows(const Volume<T>& volume, const VoxelBox& box, Inside inside, bool threaded) {
    Mask mask(volume.dims(), volume.geometry());
    if (box.empty()) return mask;
    const int64_t x0 = box.begin[0], x1 = box.end[0];
    const int64_t ny = box.end[1] - box.begin[1];
    const int64_t rows = ny * (box.end[2] - box.begin[2]);
    const int64_t grain = std::max<int64_t>(1, 32768 / (x1 - x0));
    parallelChunks(
        0, rows, grain,
        [&](int64_t rb, int64_t re) {
            alignas(64) uint8_t flags[64];
            for (int64_t r = rb; r < re; ++r) {
                const int64_t y = box.begin[1] + r % ny, z = box.begin[2] + r / ny;
                const T* src = &volume(0, y, z);
                uint64_t* dst = mask.row(y, z);
                for (int64_t w = x0 >> 6; w <= (x1 - 1) >> 6; ++w) {
                    const int64_t xs = std::max(x0, w * 64), xe = std::min(x1, w * 64 + 64);
                    if (xe - xs == 64) {
                        const T* p = src + xs;
                        for (int i = 0; i < 64; ++i) flags[i] = inside(p[i]) ? 1 : 0;
                    } else {
                        std::memset(flags, 0, sizeof flags);
                        for (int64_t x = xs; x < xe; ++x)
                            flags[x - w * 64] = inside(src[x]) ? 1 : 0;
                    }
                    dst[w] = packFlags(flags);
                }
            }
        },
        threaded);
    return mask;
}

template <typename T>
Mask classifyInteger(const Volume<T>& volume, const ThresholdInterval& interval,
                     const std::optional<VoxelBox>& region, bool threaded) {
    validate(interval);
    const VoxelBox box = resolveRegion(region, volume.dims());
    // The same set in integers: v >= lo <=> v >= ceil(lo), v <= hi <=> v <= floor(hi).
    constexpr double top = double(std::numeric_limits<T>::max());
    const double lo = std::ceil(interval.lo), hi = std::floor(interval.hi);
    if (lo > top || hi < 0.0 || lo > hi) return Mask(volume.dims(), volume.geometry());
    const T l = T(std::max(lo, 0.0)), h = T(std::min(hi, top));
    return classifyRows(
        volume, box, [l, h](T v) { return v >= l && v <= h; }, threaded);
}

}  // namespace

void validate(const ThresholdInterval& interval) {
    if (!std::isfinite(interval.lo) || !std::isfinite(interval.hi))
        throw InputError("threshold: lo and hi must be finite numbers, got [" + text::formatNumber(interval.lo) +
                         ", " + text::formatNumber(interval.hi) + "]");
    if (interval.lo > interval.hi)
        throw InputError("threshold: lo must be <= hi, got [" + text::formatNumber(interval.lo) + ", " +
                         text::formatNumber(interval.hi) + "]");
}

nlohmann::json toJson(const ThresholdInterval& interval) {
    return {{"lo", interval.lo}, {"hi", interval.hi}};
}

ThresholdInterval thresholdFromJson(const nlohmann::json& j) {
    if (!j.is_object())
        throw InputError("threshold JSON: expected an object {\"lo\": number, \"hi\": number}");
    ThresholdInterval t;
    for (const char* key : {"lo", "hi"}) {
        auto it = j.find(key);
        if (it == j.end() || !it->is_number())
            throw InputError(std::string("threshold JSON: \"") + key +
                             "\" must be a finite number" +
                             (it == j.end() ? std::string(" (missing)") : ", got " + it->dump()));
        (key[0] == 'l' ? t.lo : t.hi) = it->get<double>();
    }
    validate(t);
    return t;
}

Mask classifyThreshold(const Volume<uint8_t>& volume, const ThresholdInterval& interval,
                       const std::optional<VoxelBox>& region, bool threaded) {
    return classifyInteger(volume, interval, region, threaded);
}

Mask classifyThreshold(const Volume<uint16_t>& volume, const ThresholdInterval& interval,
                       const std::optional<VoxelBox>& region, bool threaded) {
    return classifyInteger(volume, interval, region, threaded);
}

Mask classifyThreshold(const Volume<float>& volume, const ThresholdInterval& interval,
                       const std::optional<VoxelBox>& region, bool threaded) {
    validate(interval);
    const VoxelBox box = resolveRegion(region, volume.dims());
    const double lo = interval.lo, hi = interval.hi;
    // In double, so a float voxel compares exactly; NaN fails both comparisons.
    return classifyRows(
        volume, box, [lo, hi](float v) { return double(v) >= lo && double(v) <= hi; }, threaded);
}

Mask classifyThreshold(const AnyVolume& volume, const ThresholdInterval& interval,
                       const std::optional<VoxelBox>& region, bool threaded) {
    return std::visit(
        [&](const auto& v) -> Mask {
            using T = typename std::decay_t<decltype(v)>::value_type;
            if constexpr (std::is_same_v<T, Rgb8>) {
                throw InputError(
                    "threshold: the volume is rgb8; a threshold interval needs a "
                    "scalar volume (uint8, uint16 or float32); use an ellipsoid set");
            } else {
                return classifyThreshold(v, interval, region, threaded);
            }
        },
        volume);
}

}  // namespace cryoatlas::segment
