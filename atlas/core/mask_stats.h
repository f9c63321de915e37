// What is recorded about a mask: its voxel count, its volume in mm^3 (count times the volume of
// one voxel, |det| of the voxel's world axes), and its bounds, as a voxel index box and as the
// world-mm box of those voxels' extents.
#pragma once

#include <nlohmann/json.hpp>

#include "atlas/core/mask.h"

namespace cryoatlas {

struct MaskStats {
    int64_t voxels = 0;
    double volumeMm3 = 0.0;
    bool empty = true;
    Dims minVoxel{0, 0, 0}, maxVoxel{0, 0, 0};  ///< inclusive, when not empty
    glm::dvec3 minMm{0.0}, maxMm{0.0};          ///< world box of the voxels' extents
};

/// Single pass over the words; threaded over slices, result independent of threads.
MaskStats maskStats(const Mask& mask, bool threaded = true);

/// maskStats of a mask that arrives as z-slabs (a recipe run by slabs): add() each slab's rows
/// with the z of its first row, then finish() with the whole mask's geometry.
class MaskStatsBuilder {
public:
    void add(const Mask& rows, int64_t z0, bool threaded = true);
    MaskStats finish(const Geometry& geometry) const;

private:
    int64_t mVoxels = 0;
    Dims mLo{INT64_MAX, INT64_MAX, INT64_MAX}, mHi{-1, -1, -1};
};
nlohmann::json toJson(const MaskStats& stats);

}  // namespace cryoatlas
