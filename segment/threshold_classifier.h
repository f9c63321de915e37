// Scalar classification by a threshold interval, DESIGN.md section 3: voxel v is in the mask iff
// lo <= v <= hi (both inclusive). It is the one-dimensional case of the colour ellipsoid and the
// classifier for CT and MRI. Integer volumes compare against the integer bounds ceil(lo) and
// floor(hi), which is exactly the same set and keeps the loop in integers; float volumes compare
// in double, so NaN voxels are never inside. Each 64-voxel mask word is built from 64 byte flags
// packed with one multiply per 8 voxels, so the loop has no branches.
//
// VoxelBox, the region that every classifier takes, lives here too (the colour classifier
// includes this header).
#pragma once

#include <optional>

#include <nlohmann/json.hpp>

#include "atlas/core/mask.h"
#include "atlas/core/volume.h"

namespace cryoatlas::segment {

/// A box of voxel indices, half-open: begin <= index < end on each axis.
struct VoxelBox {
    Dims begin{0, 0, 0};
    Dims end{0, 0, 0};

    bool empty() const { return end[0] <= begin[0] || end[1] <= begin[1] || end[2] <= begin[2]; }
    int64_t voxelCount() const {
        return empty() ? 0 : (end[0] - begin[0]) * (end[1] - begin[1]) * (end[2] - begin[2]);
    }
    friend bool operator==(const VoxelBox&, const VoxelBox&) = default;
};

/// The region a classifier works on: the whole volume when `region` is empty, else `region`
/// after checking 0 <= begin <= end <= dims on each axis (InputError naming the region and the
/// valid range otherwise). An empty box is valid and gives an empty mask.
VoxelBox resolveRegion(const std::optional<VoxelBox>& region, const Dims& dims);

/// A closed interval [lo, hi] of scalar values, in the volume's own units (raw uint8 or uint16
/// values, or float values such as Hounsfield units).
struct ThresholdInterval {
    double lo = 0.0;
    double hi = 0.0;
    friend bool operator==(const ThresholdInterval&, const ThresholdInterval&) = default;
};

/// Throws InputError unless lo and hi are finite and lo <= hi.
void validate(const ThresholdInterval& interval);
/// {"lo": lo, "hi": hi}.
nlohmann::json toJson(const ThresholdInterval& interval);
/// Inverse of toJson; throws InputError on a missing, non-numeric or invalid bound.
ThresholdInterval thresholdFromJson(const nlohmann::json& j);

/// The mask of voxels with lo <= v <= hi inside `region` (all false outside it); the mask has the
/// volume's dims and geometry. Throws InputError on a bad interval or region. Threaded over rows
/// when `threaded`; the result does not depend on the thread count.
Mask classifyThreshold(const Volume<uint8_t>& volume, const ThresholdInterval& interval,
                       const std::optional<VoxelBox>& region = std::nullopt, bool threaded = true);
/// As above, for 16-bit volumes.
Mask classifyThreshold(const Volume<uint16_t>& volume, const ThresholdInterval& interval,
                       const std::optional<VoxelBox>& region = std::nullopt, bool threaded = true);
/// As above, for float volumes; NaN voxels are never inside.
Mask classifyThreshold(const Volume<float>& volume, const ThresholdInterval& interval,
                       const std::optional<VoxelBox>& region = std::nullopt, bool threaded = true);
/// Dispatches on the voxel type once; throws InputError for an RGB volume (use the colour
/// classifier).
Mask classifyThreshold(const AnyVolume& volume, const ThresholdInterval& interval,
                       const std::optional<VoxelBox>& region = std::nullopt, bool threaded = true);

}  // namespace cryoatlas::segment
