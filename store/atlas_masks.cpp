// Reading a mask version's blob (store/version_grid.h, Atlas::loadMask): as the sparse grid it is stored as, or as a dense mask checked
// against the hash the catalog records.
#include <filesystem>

#include "atlas/core/error.h"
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
