// Moving source volumes between memory and the atlas: a source's voxels are stored as a raw NRRD
// blob without geometry (so the same voxels at another spacing share one blob); the geometry and
// registration live in the catalog row. Used by ingest, slice, recipes and the demo; the
// renderer and the slice views map blobs instead (source_views.h).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "atlas/core/volume.h"
#include "store/atlas.h"

namespace cryoatlas::app {

/// Checks the modality against the voxel type (rgb needs colour, ct and mri need scalars), then
/// stores the volume as a new source. Throws UsageError/InputError/ConflictError.
store::SourceRecord storeSource(store::Atlas& atlas, const std::string& name,
                                const std::string& modality, AnyVolume& volume,
                                const nlohmann::json& provenance);

/// VerificationError unless a source's blob holds the voxel type and dims its catalog row says.
void requireCatalogShape(const store::SourceRecord& source, VoxelType type, const Dims& dims);

/// Loads a source's voxels from its blob, with the catalog's geometry (including registration).
/// Throws VerificationError when the blob is missing or does not match the catalog row.
AnyVolume loadSource(const store::Atlas& atlas, const store::SourceRecord& source);

}  // namespace cryoatlas::app
