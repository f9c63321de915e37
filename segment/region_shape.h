// Region-of-interest masks from simple shapes: a box of voxels, an axis-aligned box in world mm,
// a sphere and a capped cylinder in world mm, which curators place to restrict a classifier or an
// edit to one part of the body.
//
// Rule: a voxel is in the region iff its centre is in the shape (boundaries included). For the
// world shapes the centre's position is geometry.worldFromVoxel() * (x, y, z, 1), evaluated per
// voxel as written, so a registered or oblique grid (direction, registration) is honoured and a
// voxel's membership does not depend on where a row or a thread starts. Only the voxels inside
// the shape's bounding box in voxel space are visited: the eight corners of the shape's world
// bounding box are mapped through voxelFromWorld, and their hull (plus one voxel of slack against
// rounding) clipped to the volume is scanned. So a small region in a large volume costs its own
// size. The cylinder is capped by flat disks at its two ends (not a capsule; a brush stroke is
// the capsule).
//
// Every function also gives rows z0 <= z < z1 of the region alone (ZRows), as a mask of
// (dims.x, dims.y, z1 - z0) voxels whose geometry is the rows' sub-grid: what a recipe run by
// slabs takes. The centres are still mapped from their indices in the whole volume, so each
// voxel is decided exactly as in the whole region.
#pragma once

#include <glm/glm.hpp>

#include "atlas/core/mask.h"
#include "segment/components.h"
#include "segment/voxel_box.h"

namespace cryoatlas::segment {


/// Voxels of the box with inclusive voxel corners lo..hi (clipped to the volume; a box wholly
/// outside gives an empty mask), as a mask of `dims` with geometry `g`. InputError when lo > hi on
/// an axis or `g` is invalid (Geometry::validate). Single-threaded (word spans).
Mask voxelBoxRegion(const Dims& dims, const Geometry& g, const VoxelIndex& lo,
                    const VoxelIndex& hi, ZRows rows = {});

/// Voxels whose centre's world position lies in the world axis-aligned box [lo, hi] mm
/// (inclusive). InputError for non-finite corners, lo > hi on an axis, or an invalid `g`.
/// Threaded over rows; the result does not depend on threads.
Mask worldBoxRegion(const Dims& dims, const Geometry& g, const glm::dvec3& lo,
                    const glm::dvec3& hi, ZRows rows = {});

/// Voxels whose centre lies within radiusMm of `centre` (world mm, |p - centre|^2 <= r^2).
/// InputError for a non-finite centre or radius, a negative radius, or an invalid `g`. Threaded
/// over rows; the result does not depend on threads.
Mask sphereRegion(const Dims& dims, const Geometry& g, const glm::dvec3& centre, double radiusMm, ZRows rows = {});

/// Voxels whose centre p lies in the capped cylinder of radius `radiusMm` around the segment
/// p0-p1 (world mm): 0 <= (p - p0).(p1 - p0) <= |p1 - p0|^2 and the distance from p to the line
/// through p0 and p1 is <= radiusMm. InputError for non-finite points or radius, a negative
/// radius, p0 == p1, or an invalid `g`. Threaded over rows; the result does not depend on
/// threads.
Mask cylinderRegion(const Dims& dims, const Geometry& g, const glm::dvec3& p0, const glm::dvec3& p1,
                    double radiusMm, ZRows rows = {});

}  // namespace cryoatlas::segment
