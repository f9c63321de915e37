#include "segment/voxel_box.h"

#include "atlas/core/error.h"

namespace cryoatlas::segment {

int64_t rowsEnd(const ZRows& rows, int64_t depth) {
    const int64_t z1 = rows.z1 < 0 ? depth : rows.z1;
    if (rows.z0 < 0 || rows.z0 > z1 || z1 > depth)
        throw UsageError("rows " + std::to_string(rows.z0) + " .. " + std::to_string(z1) +
                         " do not lie in a volume of " + std::to_string(depth) + " rows");
    return z1;
}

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
