// Ground-truth labels as a sparse OpenVDB grid, for a phantom too large to hold as a dense label
// volume: an Int32Grid named "labels" in voxel index space (voxel (x, y, z) is grid coordinate
// (x, y, z); background 0, the gel), with the volume's world transform. It is built slab by slab
// as the labels are made: each 8^3 block of one label becomes an active tile, a block of gel
// nothing, and only blocks that a surface crosses become leaves; the tree is pruned as it grows,
// so its memory follows the objects' surfaces, not their volume. The dense volume's content hash
// (hashVolume's) is computed as the slices pass, so a reviewer can compare it with a phantom
// generated in memory.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>

#include "atlas/core/hash.h"
#include "atlas/core/volume.h"

namespace cryoatlas::ingest {

class LabelGridBuilder {
public:
    /// Throws UsageError when a dimension exceeds OpenVDB's int32 coordinates.
    LabelGridBuilder(const Dims& dims, const Geometry& geometry);
    /// The next slices: z0 must be where the previous ones ended, and x, y the volume's.
    void add(int64_t z0, const Volume<uint8_t>& labels);
    struct Result {
        openvdb::Int32Grid::Ptr grid;
        std::string contentHash;            ///< hashVolume of the dense label volume
        std::vector<int64_t> voxelsByLabel;  ///< voxels of each label, 0 (gel) first
    };
    /// UsageError unless every slice was added.
    Result finish();

private:
    void flushBlocks(int64_t slices);

    Dims mDims;
    openvdb::Int32Grid::Ptr mGrid;
    Sha256 mHash;
    std::vector<uint8_t> mPending;  ///< up to 8 slices not yet turned into blocks
    int64_t mPendingZ = 0;          ///< the first pending slice
    int64_t mNext = 0;              ///< the slice expected next
    std::vector<int64_t> mCounts;
};

/// The labels of voxels [0, dims) of a grid made by LabelGridBuilder, as a dense volume.
Volume<uint8_t> labelsFromGrid(const openvdb::Int32Grid& grid, const Dims& dims);

/// Writes the grid as a .vdb file with `metadata` as file-level string metadata. Throws IoError
/// naming the file when it cannot be written.
void writeLabelGrid(const openvdb::Int32Grid& grid, const std::filesystem::path& file,
                    const std::map<std::string, std::string>& metadata);

}  // namespace cryoatlas::ingest
