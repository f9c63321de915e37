// Fill between slices: a curator outlines an organ on every n-th slice and the slices between are
// filled by interpolating the shapes, the tool that 3D Slicer ("Fill between slices") and
// ITK-SNAP (label interpolation) offer.
//
// Method: signed-distance (shape-based) interpolation, after Raya and Udupa (1990) and Herman et
// al. (1992). Each key slice (a slice that holds any voxel) gets a signed distance map: exact 2-D
// Euclidean distances in mm with the in-plane spacing, positive inside (the distance from a set
// voxel's centre to the nearest unset voxel's centre minus half a voxel) and negative outside
// (minus the distance from an unset voxel's centre to the nearest set voxel's centre, plus half a
// voxel). "Half a voxel" is half the smaller in-plane spacing, so every set voxel is > 0 and
// every unset voxel is < 0 and a key slice is reproduced exactly by its own map. Between two
// consecutive key slices k0 < k1, slice k holds the voxels where (1 - t) d0 + t d1 > 0, with
// t = (k - k0) / (k1 - k0). The distances are an exact separable EDT (Felzenszwalb and
// Huttenlocher's lower envelope of parabolas, 2012, the same family as Meijster et al. 2000): a
// linear scan along v (all columns at once, row by row), then the lower envelope along each row
// with the u spacing, O(pixels), computed once per key slice. A key's map covers only the
// bounding box of its shape and its two neighbours' shapes, grown by one voxel: the map is exact
// there (every set voxel is inside, and so is the nearest unset voxel of each), and it is all
// the blends need, since outside both shapes' boxes both distances are negative. So a small organ
// in a large slice costs its own size. Voxels outside the slice do not count as unset (the
// volume border is not an edge of the shape); a key slice with no unset voxel at all takes the
// slice's diagonal as its inside distance.
//
// What it does: shapes that overlap from one key slice to the next morph smoothly (a disk that
// grows or shrinks, a blob that drifts or bends by less than its own width, a contour that
// narrows into two). What it does not do: it matches nothing. A shape that does not overlap its
// counterpart on the next key slice is not moved towards it; both shrink away towards the middle
// (a disk that jumps sideways by more than its diameter leaves the slices halfway empty), and a
// thin part that shifts by more than its width breaks up in the same way. Those two tools use
// morphological contour interpolation instead (Albu et al. 2008, in ITK as
// MorphologicalContourInterpolator by Zukic et al. 2016, a remote module that Debian's ITK lacks):
// it pairs the overlapping connected components of two key slices and morphs each pair by
// iterated dilation from their intersection, aligning and extrapolating components that do not
// overlap. That keeps components apart and handles larger shifts, at a higher cost and with
// heuristics. This file keeps to the older, simpler rule: one formula per voxel, no matching, so
// its result is easy to predict and to reproduce bit for bit.
#pragma once

#include "atlas/core/mask.h"

namespace cryoatlas::segment {

/// Interpolates the shape between key slices normal to `axis` (0, 1, 2). The key slices are the
/// slices of `keys` that hold any voxel. Between two consecutive key slices k0 < k1, slice k gets
/// the voxels where the linear interpolation (weight (k - k0) / (k1 - k0)) of the two key slices'
/// signed distance maps is > 0; the key slices are copied as they are; slices before the first
/// and after the last key stay empty. Signed distance: exact 2-D Euclidean distance in mm with
/// the in-plane spacing, positive inside (distance from a set voxel's centre to the nearest unset
/// voxel's centre, minus half a voxel) and negative outside (symmetrically); half a voxel is half
/// the smaller in-plane spacing. The result has the geometry of `keys`. Throws InputError for an
/// axis other than 0, 1, 2 or an in-plane spacing that is not finite and > 0. Threaded over the
/// key slices (distance maps) and the interpolated slices (over z rows for axis 0, where slices
/// share words); the result does not depend on threads.
Mask interpolateSlices(const Mask& keys, int axis, bool threaded = true);

}  // namespace cryoatlas::segment
