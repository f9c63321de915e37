// Ingesting a source (`ingest`, the demo): a slice stack (a directory, a glob, files; PNG/TIFF/
// JPEG in natural order), a volume file (NRRD, MetaImage, NIfTI-1) or Visible Human .raw slices
// is read, optionally given its spacing and origin and down-sampled by block averaging, and stored
// as a new source; or an existing source is down-sampled into a new one that records it as its
// full-resolution source. It streams: slabs of slices are read, down-sampled and appended to the
// blob in turn, so memory stays at about two slabs however large the source (the full-resolution
// Visible Human's 39 GB included; compressed volume files are inflated as the slabs are read).
// The name and every header are checked first; the blob is adopted and the row written only when
// every slice was read, so a failed ingest leaves the atlas as it was.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "atlas/app/execution.h"
#include "ingest/downsample.h"
#include "store/atlas.h"

namespace cryoatlas::app {

struct IngestRequest {
    std::string name, modality;          ///< modality rgb, ct or mri
    std::vector<std::string> inputs;
    /// Instead of inputs: an existing source of the atlas to down-sample (say, the full-resolution
    /// slices into the 1 mm volume that is classified); the new source records it as its
    /// full-resolution source, whose slices a recipe can outline. modality "" takes its modality.
    std::string fromSource;
    std::vector<std::string> skip;       ///< slice files to leave out, by name or stem
    std::optional<glm::dvec3> spacing;   ///< mm; overrides a volume file's
    std::optional<glm::dvec3> origin;
    ingest::BlockSize downsample{1, 1, 1};
    int64_t rawWidth = 2048, rawHeight = 1216;  ///< Visible Human .raw slices
    size_t slabBytes = 0;  ///< input bytes read at a time; 0: SourceStream's default
};

/// Stores the source; its record (with provenance). ConflictError (field "name") when the name
/// is taken, UsageError for a request that does not fit the inputs (skip with a volume file; a
/// derived source without a down-sampling block, or with inputs, spacing or origin),
/// NotFoundError for an unknown fromSource.
store::SourceRecord ingestSource(store::Atlas& atlas, const IngestRequest& r, const Execution& exec);

}  // namespace cryoatlas::app
