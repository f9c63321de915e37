// Reading a mask version's blob (store/version_grid.h, Atlas::loadMask): as the sparse grid it is stored as, or as a dense mask checked
// against the hash the catalog records.
#include <filesystem>

#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "atlas/core/mask_grid.h"
#include "store/version_grid.h"

namespace cryoatlas::store {

openvdb::MaskGrid::Ptr readVersionGrid(const Atlas& atlas, const VersionRecord& v, int64_t* blobBytes) {
    if (v.kind != VersionKind::Mask)
        throw UsageError(v.ref() + " is a " + std::string(versionKindName(v.kind)) +
                         " and has no mask");
    const auto path = atlas.blobs().existingPath(v.blob, v.ref() + " (its mask)");
    try {
        auto grid = cryoatlas::readMaskGrid(path);
        if (blobBytes) *blobBytes = int64_t(std::filesystem::file_size(path));
        return grid;
    } catch (const VerificationError&) {
        throw;
    } catch (const IoError& e) {
        throw VerificationError(v.ref() + ": its mask blob cannot be read: " + e.what());
    } catch (const Error& e) {
        throw VerificationError(v.ref() + ": its mask blob is damaged: " + e.what());
    } catch (const std::filesystem::filesystem_error& e) {
        throw VerificationError(v.ref() + ": its mask blob cannot be read: " + e.what());
    }
}

void Atlas::checkMaskBlob(const VersionRecord& v) const {
    if (v.kind != VersionKind::Mask)
        throw UsageError(v.ref() + " is a " + std::string(versionKindName(v.kind)) +
                         " and has no mask");
    const SourceRecord src = source(v.source);
    const openvdb::MaskGrid::Ptr grid = readVersionGrid(*this, v);
    // The whole-mask decode refuses voxels outside the grid; by rows, the bounding box does.
    openvdb::CoordBBox box;
    if (grid->tree().evalActiveVoxelBoundingBox(box) &&
        (box.min().x() < 0 || box.min().y() < 0 || box.min().z() < 0 ||
         box.max().x() >= src.dims[0] || box.max().y() >= src.dims[1] || box.max().z() >= src.dims[2]))
        throw VerificationError(v.ref() + ": its mask blob has voxels outside the source's grid");
    Sha256 h;
    h.update(maskHashHeader(src.dims));
    constexpr int64_t kRows = 64;
    for (int64_t z0 = 0; z0 < src.dims[2]; z0 += kRows) {
        const Mask rows =
            maskRowsFromGrid(*grid, src.dims, src.geometry, z0, std::min(src.dims[2], z0 + kRows));
        h.update(rows.words(), size_t(rows.wordCount()) * sizeof(uint64_t));
    }
    const std::string hex = h.hex();
    if (hex != v.maskHash)
        throw VerificationError(v.ref() + ": its mask blob decodes to hash " + hex.substr(0, 12) +
                                "..., but the catalog records " + v.maskHash.substr(0, 12) + "...");
}

Mask Atlas::loadMask(const VersionRecord& v) const {
    if (v.kind != VersionKind::Mask)
        throw UsageError(v.ref() + " is a " + std::string(versionKindName(v.kind)) +
                         " and has no mask");
    const SourceRecord src = source(v.source);
    Mask mask = maskFromGrid(*readVersionGrid(*this, v), src.dims, src.geometry);
    const std::string h = hashMask(mask);
    if (h != v.maskHash)
        throw VerificationError(v.ref() + ": its mask blob decodes to hash " + h.substr(0, 12) +
                                "..., but the catalog records " + v.maskHash.substr(0, 12) + "...");
    return mask;
}

}  // namespace cryoatlas::store
