#include "segment/voxel_box.h"

#include "atlas/core/error.h"

namespace cryoatlas::segment {

VoxelBox resolveRegion(const std::optional<VoxelBox>& region, const Dims& dims) {
    if (!region) return VoxelBox{{0, 0, 0}, dims};
    const VoxelBox& b = *region;
    for (int a = 0; a < 3; ++a)
        if (b.begin[a] < 0 || b.begin[a] > b.end[a] || b.end[a] > dims[a])
            throw InputError("region: box " + formatDims(b.begin) + " .. " + formatDims(b.end) +
                             " must satisfy 0 <= begin <= end <= " + formatDims(dims) +
                             " (half-open voxel indices) on every axis");
    return b;
}

}  // namespace cryoatlas::segment
