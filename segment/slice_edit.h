// Manual slice edits: a polygon outlined on slice z, in voxel coordinates of that slice, is added
// to (set) or removed from (cleared in) a mask. This is how curators fix extended organs by hand.
//
// The one polygon rule of the project (sample collection reuses polygonSpans): voxel (x, y) is
// inside iff its centre, the point (x, y) (voxel centres are at integer indices), is inside the
// polygon by the even-odd rule, with the half-open tie rule of scanline rasterisation:
//   - an edge crosses scanline y iff min(y_a, y_b) <= y < max(y_a, y_b) (horizontal edges never
//     cross; a vertex on the scanline counts for the edge that leaves upwards only);
//   - the sorted crossings c_0 <= c_1 <= ... pair up, and x is inside iff c_2k <= x < c_2k+1: a
//     centre exactly on a left edge is in, exactly on a right edge is out.
// So a centre is inside iff an odd number of crossings lie strictly to its right, and two
// polygons sharing an edge (in either direction) split the voxels along it with no gap and no
// overlap: each crossing is computed from the edge's lower end point, identically for both.
// Vertices may be fractional; polygons may be concave or self-intersecting (even-odd). The scan
// is O(rows * edges), which is instant for hand-drawn outlines.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "atlas/core/mask.h"

namespace cryoatlas::segment {

/// One horizontal span of inside voxels: row y, voxels x0 <= x < x1.
struct Span {
    int64_t y = 0;
    int64_t x0 = 0;
    int64_t x1 = 0;
    friend bool operator==(const Span&, const Span&) = default;
};

/// The inside voxels of `polygon` (vertices in voxel coordinates; the last vertex joins the
/// first) by the rule above, clipped to 0 <= x < width, 0 <= y < height; spans in increasing y,
/// then x, non-empty and disjoint. Throws InputError for fewer than 3 vertices, a NaN, infinite
/// or beyond +-1e15 vertex (naming it), or a negative width or height. Pure, single-threaded.
std::vector<Span> polygonSpans(const std::vector<glm::dvec2>& polygon, int64_t width,
                               int64_t height);

enum class EditMode { Add, Remove };

/// A polygon to add to or remove from slice z.
struct SliceEdit {
    int64_t z = 0;
    EditMode mode = EditMode::Add;
    std::vector<glm::dvec2> polygon;  ///< (x, y) in voxel coordinates of slice z
};

/// Applies one edit in place: sets (Add) or clears (Remove) the polygon's inside voxels on slice
/// edit.z, clipped to the slice. Throws InputError when z is outside [0, dims.z) (naming it and
/// the range) or the polygon is invalid (as polygonSpans). Single-threaded (one slice).
void applySliceEdit(Mask& mask, const SliceEdit& edit);

/// A copy of `mask` with `edits` applied in order. Errors as applySliceEdit; all edits are
/// validated before any is applied.
Mask applySliceEdits(const Mask& mask, const std::vector<SliceEdit>& edits);

}  // namespace cryoatlas::segment
