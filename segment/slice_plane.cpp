#include "segment/slice_plane.h"

#include "atlas/core/error.h"
#include "segment/slice_edit.h"

namespace cryoatlas::segment {

std::string axisName(int axis) {
    switch (axis) {
        case 0: return "x";
        case 1: return "y";
        case 2: return "z";
    }
    return "?";
}

int axisFromName(const std::string& name) {
    if (name == "x") return 0;
    if (name == "y") return 1;
    if (name == "z") return 2;
    throw InputError("axis '" + name + "' is unknown; valid: x, y, z");
}

std::array<int, 2> planeAxes(int axis) {
    switch (axis) {
        case 0: return {1, 2};
        case 1: return {0, 2};
        default: return {0, 1};
    }
}

void validatePlane(const SlicePlane& plane, const Dims& dims, const std::string& what) {
    if (plane.axis < 0 || plane.axis > 2)
        throw InputError(what + ": axis " + std::to_string(plane.axis) + " is not x, y or z");
    if (plane.index < 0 || plane.index >= dims[size_t(plane.axis)])
        throw InputError(what + ": slice " + std::to_string(plane.index) + " along " +
                         axisName(plane.axis) + " is outside the volume " + formatDims(dims) +
                         " (valid: 0 <= slice < " + std::to_string(dims[size_t(plane.axis)]) +
                         ")");
}

namespace {

Mask emptySlice(const Mask& mask, const SlicePlane& plane) {
    const std::array<int, 2> a = planeAxes(plane.axis);
    Geometry g;
    const glm::dvec3& s = mask.geometry().spacing;
    g.spacing = {s[a[0]], s[a[1]], s[plane.axis]};
    return Mask({mask.dim(a[0]), mask.dim(a[1]), 1}, g);
}

}  // namespace

Mask extractSlice(const Mask& mask, const SlicePlane& plane) {
    validatePlane(plane, mask.dims(), "slice");
    Mask out = emptySlice(mask, plane);
    const int64_t nu = out.dim(0), nv = out.dim(1);
    if (plane.axis == 2) {
        for (int64_t y = 0; y < nv; ++y)
            std::copy(mask.row(y, plane.index), mask.row(y, plane.index) + mask.wordsPerRow(),
                      out.row(y, 0));
    } else if (plane.axis == 1) {
        for (int64_t z = 0; z < nv; ++z)
            std::copy(mask.row(plane.index, z), mask.row(plane.index, z) + mask.wordsPerRow(),
                      out.row(z, 0));
    } else {
        const int64_t x = plane.index;
        for (int64_t z = 0; z < nv; ++z)
            for (int64_t y = 0; y < nu; ++y)
                if (mask.get(x, y, z)) out.set(y, z, 0, true);
    }
    return out;
}

void insertSlice(Mask& mask, const SlicePlane& plane, const Mask& slice) {
    validatePlane(plane, mask.dims(), "slice");
    const std::array<int, 2> a = planeAxes(plane.axis);
    if (slice.dim(0) != mask.dim(a[0]) || slice.dim(1) != mask.dim(a[1]) || slice.dim(2) != 1)
        throw UsageError("slice of dims " + formatDims(slice.dims()) + " does not fit plane " +
                         axisName(plane.axis) + " of " + formatDims(mask.dims()));
    const int64_t nu = slice.dim(0), nv = slice.dim(1);
    if (plane.axis == 2) {
        for (int64_t y = 0; y < nv; ++y)
            std::copy(slice.row(y, 0), slice.row(y, 0) + slice.wordsPerRow(), mask.row(y, plane.index));
    } else if (plane.axis == 1) {
        for (int64_t z = 0; z < nv; ++z)
            std::copy(slice.row(z, 0), slice.row(z, 0) + slice.wordsPerRow(), mask.row(plane.index, z));
    } else {
        const int64_t x = plane.index;
        for (int64_t z = 0; z < nv; ++z)
            for (int64_t y = 0; y < nu; ++y) mask.set(x, y, z, slice.get(y, z, 0));
    }
}

Mask rasterizePolygon(const std::vector<glm::dvec2>& polygon, const SlicePlane& plane,
                      const Dims& dims, const std::string& what) {
    validatePlane(plane, dims, what);
    const std::array<int, 2> a = planeAxes(plane.axis);
    Mask out({dims[size_t(a[0])], dims[size_t(a[1])], 1});
    std::vector<Span> spans;
    try {
        spans = polygonSpans(polygon, out.dim(0), out.dim(1));
    } catch (const InputError& e) {
        throw InputError(what + ": " + e.what());
    }
    if (spans.empty())
        throw InputError(what + ": the polygon contains no voxel centre of " + axisName(plane.axis) +
                         " slice " + std::to_string(plane.index) + " (" +
                         std::to_string(out.dim(0)) + "x" + std::to_string(out.dim(1)) +
                         " voxels): it lies off the slice or is thinner than a voxel");
    for (const Span& s : spans)
        for (int64_t u = s.x0; u < s.x1; ++u) out.set(u, s.y, 0, true);
    return out;
}

}  // namespace cryoatlas::segment
