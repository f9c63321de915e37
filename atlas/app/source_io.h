// Moving source volumes into and out of the atlas: a source's voxels are stored as a raw NRRD
// blob without geometry (so the same voxels at another spacing share one blob); the geometry and
// registration live in the catalog row. Sources go in slab by slab from a reader (files larger
// than memory stream through; a volume in memory takes the same route), optionally down-sampled
// on the way, with the blob and content hashes computed as the bytes pass. Used by ingest,
// slice, recipes and the demo; the renderer and the slice views map blobs instead
// (source_views.h).
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "atlas/core/volume.h"
#include "ingest/downsample.h"
#include "atlas/core/slab_reader.h"
#include "store/atlas.h"

namespace cryoatlas::app {

/// How a source streams into the atlas.
struct SourceStream {
    ingest::BlockSize downsample{1, 1, 1};  ///< block averaging on the way in
    size_t slabBytes = size_t(64) << 20;    ///< input bytes read at a time (at least one block)
};

/// Checks the modality against the voxel type (rgb needs colour, ct and mri need scalars) and
/// the geometry (the input's, with any overrides), then stores what `reader` yields as a new
/// source, slab by slab: memory is about one input slab and one output slab, whatever the size
/// of the source. Advances `progress` per input slice. `completeProvenance`, when given, adds to
/// the provenance what is known only once every slice was read. When anything fails the atlas
/// is as it was. Throws UsageError/InputError/ConflictError/CancelledError.
store::SourceRecord storeSource(
    store::Atlas& atlas, const std::string& name, const std::string& modality,
    SlabReader& reader, const Geometry& geometry, const nlohmann::json& provenance,
    const SourceStream& stream = {}, Progress& progress = Progress::none(),
    const std::function<void(nlohmann::json&)>& completeProvenance = {});
/// The same for a volume in memory, with its own geometry.
store::SourceRecord storeSource(store::Atlas& atlas, const std::string& name,
                                const std::string& modality, const AnyVolume& volume,
                                const nlohmann::json& provenance);

/// VerificationError unless a source's blob holds the voxel type and dims its catalog row says.
void requireCatalogShape(const store::SourceRecord& source, VoxelType type, const Dims& dims);

/// A source's voxels read by z-slabs from its blob in place (a recipe run by slabs), with the
/// catalog's geometry. Throws VerificationError when the blob is missing, does not match the
/// catalog row, or a slab of it cannot be read.
std::unique_ptr<SlabReader> openSource(const store::Atlas& atlas, const store::SourceRecord& source);

/// Loads a source's voxels from its blob, with the catalog's geometry (including registration).
/// Throws VerificationError when the blob is missing or does not match the catalog row.
AnyVolume loadSource(const store::Atlas& atlas, const store::SourceRecord& source);

}  // namespace cryoatlas::app
