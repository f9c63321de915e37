// Scalar classification by a threshold interval, DESIGN.md section 3: voxel v is in the mask iff
// lo <= v <= hi (both inclusive). It is the one-dimensional case of the colour ellipsoid and the
// classifier for CT and MRI. Integer volumes compare against the integer bounds ceil(lo) and
// floor(hi), which is exactly the same set and keeps the loop in integers; float volumes compare
// in double, so NaN voxels are never inside. Each 64-voxel mask word is built from 64 byte flags
// packed with one multiply per 8 voxels, so the loop has no branches.
#pragma once

#include <optional>

#include <nlohmann/json.hpp>

#include "atlas/core/mask.h"
#include "atlas/core/volume.h"
#include "segment/voxel_box.h"

namespace cryoatlas::segment {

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
