// Brush strokes, as curators paint with the mouse: a sphere (3-D brush) or a disk in one slice
// (2-D brush) of a given radius in mm, swept along the polyline of the pointer positions.
//
// Rule: a voxel is painted iff its centre lies within the radius of the polyline, distances in
// mm (index differences scaled by the spacing, so on a 0.33 x 0.33 x 1 mm grid a sphere spans
// three times as many voxels in x as in z). The swept sphere of one segment is a capsule; the
// stroke is the union of its segments' capsules, so it has no gaps at the joints whatever the
// angle, and painting is independent of the points' order. Each segment is tested only over its
// own bounding box, and on each row only over the row's chord of the cylinder around the
// segment's line (plus a voxel), exactly per voxel centre (point-to-segment distance with the
// projection clamped to the segment): a short stroke in a large volume costs its size, not the
// volume's, and a long diagonal one its own volume, not its box's.
// The stroke is in voxel index coordinates (what a viewer knows under the pointer); the mask
// carries the given geometry for the caller to combine with others.
#pragma once

#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include "atlas/core/mask.h"
#include "segment/voxel_box.h"

namespace cryoatlas::segment {

/// A brush stroke: a sphere of radius `radiusMm` swept along the polyline through `points`
/// (voxel index coordinates, fractional allowed; one point is one sphere). With `planeAxis` set
/// (0, 1, 2), a 2-D brush: the stroke paints only the slice normal to planeAxis that holds the
/// points (every point must have the same integer coordinate along planeAxis, InputError
/// otherwise), i.e. disks in that slice.
struct BrushStroke {
    double radiusMm = 1.0;
    std::vector<glm::dvec3> points;
    std::optional<int> planeAxis;
};

/// The voxels whose centre lies within radiusMm (Euclidean, distances scaled by the spacing) of
/// the stroke's polyline, as a mask of `dims` with `geometry`; parts of the stroke outside the
/// volume are clipped away (a stroke wholly outside, or a 2-D stroke on a slice outside, gives an
/// empty mask). InputError for no points, a non-finite or non-positive radius, non-finite points
/// (or beyond +-1e15 voxels), spacing not finite and positive, a planeAxis other than 0, 1, 2,
/// or 2-D points that are not on one integer slice. Touches only the stroke's bounding box (fast
/// for small strokes in large volumes). Threaded over the z slices of that box; the result does not
/// depend on threads.
/// With `rows`, only rows z0 <= z < z1 of that mask, as a mask of those rows on their sub-grid
/// (each voxel decided as in the whole mask).
Mask brushMask(const BrushStroke& stroke, const Dims& dims, const Geometry& geometry,
               bool threaded = true, ZRows rows = {});

}  // namespace cryoatlas::segment
