// Ingesting a source (`ingest`, the demo): a slice stack (a directory, a glob, files; PNG/TIFF/
// JPEG in natural order), a volume file (NRRD, MetaImage, NIfTI-1) or Visible Human .raw slices
// is read, optionally given its spacing and origin and down-sampled by block averaging, and stored
// as a new source. The name is checked first, and everything is read and checked before the
// atlas is touched, so a failed ingest leaves the atlas as it was.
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
    std::vector<std::string> skip;       ///< slice files to leave out, by name or stem
    std::optional<glm::dvec3> spacing;   ///< mm; overrides a volume file's
    std::optional<glm::dvec3> origin;
    ingest::BlockSize downsample{1, 1, 1};
    int64_t rawWidth = 2048, rawHeight = 1216;  ///< Visible Human .raw slices
};

/// Stores the source; its record (with provenance). ConflictError (field "name") when the name
/// is taken, UsageError for a request that does not fit the inputs (skip with a volume file).
store::SourceRecord ingestSource(store::Atlas& atlas, const IngestRequest& r, const Execution& exec);

}  // namespace cryoatlas::app
