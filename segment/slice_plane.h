// SlicePlane: one slice of a volume normal to an index axis, as curators draw on them (axial z,
// coronal y, sagittal x). In-plane coordinates (u, v) are the two other index axes in increasing
// order: a z slice has (u, v) = (x, y), a y slice (x, z), an x slice (y, z). So a polygon on a z
// slice keeps the (x, y) voxel coordinates that format-1 recipes use, and every plane is drawn
// with its lower-numbered axis across. A slice is handled as a Mask of dims (nu, nv, 1), which
// lets every 2-D operation reuse the bit-packed mask code.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "atlas/core/mask.h"

namespace cryoatlas::segment {

struct SlicePlane {
    int axis = 2;       ///< 0 = x (sagittal), 1 = y (coronal), 2 = z (axial)
    int64_t index = 0;  ///< the slice along `axis`
    friend bool operator==(const SlicePlane&, const SlicePlane&) = default;
};

/// "x", "y", "z" (and the inverse: InputError naming the valid names).
std::string axisName(int axis);
int axisFromName(const std::string& name);

/// The in-plane axes (u, v) of a plane normal to `axis`: x -> (1, 2), y -> (0, 2), z -> (0, 1).
std::array<int, 2> planeAxes(int axis);

/// Throws InputError naming `what` unless the axis is 0..2 and 0 <= index < dims[axis].
void validatePlane(const SlicePlane& plane, const Dims& dims, const std::string& what);

/// The voxel index of in-plane (u, v) on `plane`.
inline std::array<int64_t, 3> voxelOnPlane(const SlicePlane& plane, int64_t u, int64_t v) {
    const std::array<int, 2> a = planeAxes(plane.axis);
    std::array<int64_t, 3> p{};
    p[size_t(plane.axis)] = plane.index;
    p[size_t(a[0])] = u;
    p[size_t(a[1])] = v;
    return p;
}

/// The plane's voxels as a mask of dims (dims[u], dims[v], 1), spacing (spacing[u],
/// spacing[v], spacing[axis]). Plane as validatePlane. Single-threaded (one slice).
Mask extractSlice(const Mask& mask, const SlicePlane& plane);

/// Writes `slice` (dims as extractSlice gives) into the plane's voxels of `mask`. Throws
/// UsageError when the slice's dims do not match. Single-threaded.
void insertSlice(Mask& mask, const SlicePlane& plane, const Mask& slice);

/// The inside voxels of `polygon` ((u, v) coordinates of `plane`) by the project's one polygon
/// rule (polygonSpans), as a slice mask of dims (dims[u], dims[v], 1). Throws InputError for an
/// invalid polygon or plane, or one that contains no voxel centre of the slice ("off the slice",
/// naming `what`). Pure.
Mask rasterizePolygon(const std::vector<glm::dvec2>& polygon, const SlicePlane& plane,
                      const Dims& dims, const std::string& what);

}  // namespace cryoatlas::segment
