// VoxelBox: the region of interest every classifier takes, a box of voxel indices, half-open
// (begin <= index < end on each axis). A recipe's "region.box" becomes one.
#pragma once

#include <optional>

#include "atlas/core/geometry.h"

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

/// Rows z0 <= z < z1 of a volume (z1 < 0: to the last row): the part of a whole-volume shape
/// (a region, a brush stroke) that a recipe run by slabs asks for, as a mask of those rows.
struct ZRows {
    int64_t z0 = 0;
    int64_t z1 = -1;
};

/// The rows' end in a volume of `depth` rows; UsageError unless 0 <= z0 <= z1 <= depth.
int64_t rowsEnd(const ZRows& rows, int64_t depth);

/// The region a classifier works on: the whole volume when `region` is empty, else `region`
/// after checking 0 <= begin <= end <= dims on each axis (InputError naming the region and the
/// valid range otherwise). An empty box is valid and gives an empty mask.
VoxelBox resolveRegion(const std::optional<VoxelBox>& region, const Dims& dims);

}  // namespace cryoatlas::segment
