// Down-sampling by block averaging: each output voxel is the mean of a bx x by x bz block of
// input voxels (the method averaged 3 x 3 pixels in-plane to reach 1 mm voxels). Integer types
// round half up; Rgb8 averages each channel. Incomplete blocks at the far edges are dropped. The
// spacing is multiplied by the block size and the origin moves to the first block's centre, so
// world positions of structures are unchanged.
#pragma once

#include <array>

#include "atlas/core/volume.h"

namespace cryoatlas::ingest {

/// Block sizes along x, y, z; each >= 1.
using BlockSize = std::array<int64_t, 3>;

/// The dims and geometry that down-sampling a volume of `dims` and `geometry` gives. Throws
/// UsageError when a block size is < 1 or larger than the volume along that axis.
struct DownsampledGrid {
    Dims dims;
    Geometry geometry;
};
DownsampledGrid downsampledGrid(const Dims& dims, const Geometry& geometry, const BlockSize& block);

/// Block-averaged copy of `volume`. Throws UsageError when a block size is < 1 or larger than
/// the volume along that axis. Threaded over output slices; the result does not depend on it.
AnyVolume downsample(const AnyVolume& volume, const BlockSize& block, bool threaded = true);

}  // namespace cryoatlas::ingest
