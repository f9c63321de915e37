// Moving a mask onto another grid: an entry drawn on one volume (or at one resolution) is
// combined with a volume sampled differently, e.g. a mask on the 1 mm overview applied to the
// 0.33 mm colour slices, or a mask after its source was re-registered.
//
// Rule: nearest neighbour at voxel centres through world coordinates. Target voxel v is set iff
// the source voxel round(source.voxelFromWorld * target.worldFromVoxel * v) (half away from zero,
// std::round) lies inside the source and is set. Nearest neighbour keeps a mask binary and
// keeps labels exact (no threshold to choose, as linear interpolation would need), and with the
// composed transform evaluated at voxel centres it handles any affine relation between the
// grids: scaling, translation, oblique directions and registrations. The composed matrix M is
// computed once, and each target row evaluates it as M[0] x + (M[1] y + M[2] z + M[3]): one
// multiply-add per coordinate and voxel, exact where the grids differ by power-of-two scalings
// and whole-voxel shifts (so exact ties stay ties). When the transform keeps rows on rows (no
// rotation between the grids) the source row is found once per target row. Ties (a target
// centre exactly halfway between source centres, as with a grid of exactly half the spacing and
// the same origin) go away from zero, so with non-negative indices to the higher source index.
#pragma once

#include "atlas/core/mask.h"

namespace cryoatlas::segment {

/// True when two grids are the same: equal dims and worldFromVoxel equal within 1e-9 mm per
/// entry. Pure.
bool sameGrid(const Dims& a, const Geometry& ga, const Dims& b, const Geometry& gb);

/// `mask` resampled onto the grid (dims, geometry) by nearest neighbour at voxel centres through
/// world coordinates: voxel v is set iff the voxel of `mask` whose index is
/// round(mask.geometry().voxelFromWorld * geometry.worldFromVoxel * v) (half away from zero) lies
/// inside `mask` and is set. A copy (with the new geometry) when sameGrid. InputError when either
/// geometry is invalid (Geometry::validate). Threaded over slices; deterministic.
Mask resampleMask(const Mask& mask, const Dims& dims, const Geometry& geometry,
                  bool threaded = true);

}  // namespace cryoatlas::segment
