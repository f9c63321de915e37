// Ground-truth labels as sparse OpenVDB grids, for a phantom too large to hold as a dense label
// volume: one MaskGrid per label (1 .. 255; 0, the gel, has none) in voxel index space (voxel
// (x, y, z) is grid coordinate (x, y, z)), with the volume's world transform, named by the
// caller (the phantom's object names). They are built slab by slab as the labels are made: an
// 8^3 block of one label becomes an active tile of that label's grid, and a block that a surface
// crosses becomes a 64-byte leaf in the grid of each label it holds; the trees are pruned as they
// grow, so memory follows the objects' surfaces, not their volume (a grid of int32 labels held
// 2 KB per surface block). They are the form an atlas entry's mask takes, so an object's truth
// is directly comparable with an entry. The dense volume's content hash (hashVolume's) is
// computed as the slices pass, so a reviewer can compare it with a phantom generated in memory.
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
        std::vector<openvdb::MaskGrid::Ptr> grids;  ///< [label - 1], up to the largest label seen
        std::string contentHash;                    ///< hashVolume of the dense label volume
        std::vector<int64_t> voxelsByLabel;         ///< voxels of each label, 0 (gel) first
    };
    /// UsageError unless every slice was added.
    Result finish();

private:
    void flushBlocks(int64_t slices);
    openvdb::MaskGrid& grid(uint8_t label);

    Dims mDims;
    openvdb::math::Transform::Ptr mTransform;
    std::vector<openvdb::MaskGrid::Ptr> mGrids;  ///< [label - 1], made on first use
    Sha256 mHash;
    std::vector<uint8_t> mPending;  ///< up to 8 slices not yet turned into blocks
    int64_t mPendingZ = 0;          ///< the first pending slice
    int64_t mNext = 0;              ///< the slice expected next
    std::vector<int64_t> mCounts;
};

/// The labels of voxels [0, dims) painted back from grids made by LabelGridBuilder (grid i holds
/// label i + 1), as a dense volume.
Volume<uint8_t> labelsFromGrids(const std::vector<openvdb::MaskGrid::Ptr>& grids, const Dims& dims);

/// Writes the grids as one .vdb file, grid i named names[i] (UsageError when a grid has no name),
/// with `metadata` as file-level string metadata. Throws IoError naming the file when it cannot
/// be written.
void writeLabelGrids(const std::vector<openvdb::MaskGrid::Ptr>& grids,
                     const std::vector<std::string>& names, const std::filesystem::path& file,
                     const std::map<std::string, std::string>& metadata);

}  // namespace cryoatlas::ingest
