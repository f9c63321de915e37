// Reading a volume by z-slabs, so that a source larger than memory can be ingested with bounded
// memory: a reader knows the volume's voxel type, dims and geometry when it is opened (having
// checked what it can without reading the voxels), and then fills slabs of consecutive slices on
// request. The slice-stack, Visible Human .raw and volume-file readers of ingest implement it
// (ingest/slice_stack.h, vh_raw.h, volume_file.h); readWhole turns any of them into one Volume,
// which is how the whole-volume readers are built, so both routes decode the same way. It lives
// in core because segment reads sources through it too (a recipe run by slabs), without linking
// ingest.
#pragma once

#include <cstdint>
#include <memory>

#include "atlas/core/progress.h"
#include "atlas/core/volume.h"

namespace cryoatlas {

class SlabReader {
public:
    virtual ~SlabReader() = default;
    virtual VoxelType type() const = 0;
    virtual const Dims& dims() const = 0;
    /// The geometry recorded in the input (identity for slice stacks and .raw slices).
    virtual Geometry geometry() const { return {}; }
    /// Fills `slab` (of type(), dims x and y as dims(), any depth n) with slices [z0, z0 + n).
    /// Advances `progress` by one per slice. Threaded over slices where the format allows; the
    /// voxels do not depend on it. Throws InputError naming the file that cannot be read.
    virtual void read(int64_t z0, AnyVolume& slab, Progress& progress, bool threaded) = 0;
    /// A hint that slices [z0, z1) will be read soon, so that a reader of a file can have the
    /// kernel fetch them in the background (many reads in flight keep a disk busy; one read of a
    /// few slices at a time does not). Nothing by default.
    virtual void willNeed(int64_t /*z0*/, int64_t /*z1*/) {}
};

/// UsageError unless `slab` is of the reader's type and x, y size and fits at z0 in its volume
/// (`what` names the volume): the check each reader's read() makes first.
void requireSlabFits(const SlabReader& reader, int64_t z0, const AnyVolume& slab,
                     const std::string& what);

/// A reader over a volume already in memory (not owned; must outlive the reader), so that
/// in-memory volumes take the same route into the atlas as files do.
std::unique_ptr<SlabReader> memoryReader(const AnyVolume& volume);
std::unique_ptr<SlabReader> memoryReader(AnyVolume&& volume) = delete;  // would dangle

/// The whole volume, with the reader's geometry, read as one slab ("reading <label>" progress
/// stage in slices).
AnyVolume readWhole(SlabReader& reader, const std::string& label, Progress& progress,
                    bool threaded = true);

}  // namespace cryoatlas
