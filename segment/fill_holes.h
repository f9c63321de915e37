// Hole filling of binary masks, in 3-D and slice by slice in 2-D.
//
// A hole is a connected component of the background (the complement of the mask inside the
// volume) that touches no voxel on the volume border; ITK's BinaryFillholeImageFilter defines it
// the same way (the components of the inverted image with no pixel on the border are added). With
// a region, a background component that has any voxel outside the region is not a hole either, so
// only holes lying wholly inside the region are filled (the region acts like a second border).
//
// Algorithm: the complement is labelled with the run-based union-find of components.h
// (labelComponentRuns), so the work is proportional to the runs of background, not its voxels.
// One parallel pass over the runs marks every component that has a run on a border row, a run
// reaching x = 0 or x = dims.x, or a run meeting a voxel outside the region (word tests on the
// region row); the runs of the unmarked components are then ORed into a copy of the mask, whole
// words at a time. The 2-D version fills every slice normal to an axis independently: slices
// normal to z are contiguous rows and are labelled one by one as (dims.x, dims.y, 1) masks whose
// z faces are no border; slices normal to y are a row permutation away from that, and slices
// normal to x are brought there by 64x64 bit-matrix transposes (the y-z planes become contiguous),
// filled and transposed back. Each slice, and each output row, depends on the input only, so the
// result is identical for any thread count.
#pragma once

#include "atlas/core/mask.h"
#include "segment/components.h"

namespace cryoatlas::segment {

/// Fills the 3-D holes of `mask`: every background voxel whose `background`-connected component
/// of the background touches neither the volume border nor a voxel outside `region` (when region
/// is non-null; region has the mask's dims), i.e. contains no voxel on the border and none outside
/// the region. Background connectivity 6 (the default) equals ITK's BinaryFillholeImageFilter with
/// FullyConnected off, 26 with it on; 18 is allowed too. The result keeps the mask's geometry and
/// contains the mask. Threaded (labelling and row passes); identical for any thread count. Throws
/// InputError when the region's dims differ from the mask's, or as labelComponentRuns.
Mask fillHoles(const Mask& mask, Connectivity background = Connectivity::Face6,
               const Mask* region = nullptr, bool threaded = true);

/// The same in 2-D on every slice normal to `axis` (0, 1, 2) independently: background 6 means
/// 4-connected in the plane, 18 and 26 mean 8-connected; the slice's edges are its border.
/// Threaded over slices; identical for any thread count. Throws InputError for an axis other than
/// 0, 1, 2 or a region of other dims.
Mask fillHolesPerSlice(const Mask& mask, int axis, Connectivity background = Connectivity::Face6,
                       const Mask* region = nullptr, bool threaded = true);

}  // namespace cryoatlas::segment
