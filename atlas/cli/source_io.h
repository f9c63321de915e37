// Moving source volumes between memory and the atlas: a source's voxels are stored as a raw NRRD
// blob without geometry (so the same voxels at another spacing share one blob); the geometry and
// registration live in the catalog row. Used by ingest, slice and demo.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "atlas/core/volume.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

/// Checks the modality against the voxel type (rgb needs colour, ct and mri need scalars), then
/// stores the volume as a new source. Throws UsageError/InputError/ConflictError.
store::SourceRecord storeSource(store::Atlas& atlas, const std::string& name,
                                const std::string& modality, AnyVolume& volume,
                                const nlohmann::json& provenance);

/// Loads a source's voxels from its blob, with the catalog's geometry (including registration).
/// Throws VerificationError when the blob is missing or does not match the catalog row.
AnyVolume loadSource(const store::Atlas& atlas, const store::SourceRecord& source);

}  // namespace cryoatlas::cli
