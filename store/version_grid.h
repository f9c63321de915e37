// A mask version's stored grid as it is: the sparse OpenVDB grid the renderer and the server's
// "which entries hold this voxel" read. Apart from store/atlas.h, which names no OpenVDB type,
// so that what only reads the catalog (ls, log, show) does not load OpenVDB.
#pragma once

#include <cstdint>

#include <openvdb/openvdb.h>

#include "store/atlas.h"

namespace cryoatlas::store {

/// Version `v`'s stored grid (sparse, not hash-checked: Atlas::loadMask checks), and the bytes of
/// its blob. UsageError when `v` is no mask version; VerificationError when the blob is missing
/// or damaged.
openvdb::MaskGrid::Ptr readVersionGrid(const Atlas& atlas, const VersionRecord& v,
                                       int64_t* blobBytes = nullptr);

}  // namespace cryoatlas::store
