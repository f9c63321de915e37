// The samples file that `sample --add-to` grows and `fit` reads:
// {"format": "cryoatlas-samples-2", "source": {"name", "hash"},
//  "outlines": [{"axis", "slice", "polygon"}], "samples": [[r, g, b], ...]}. It keeps the
// outlines (as a format-2 recipe records them) beside the colour triples they gave, and the hash
// of the source they were drawn on, so that outlines from two sources never mix. Files of format
// cryoatlas-samples-1 (outlines {"z", "polygon"} on z slices) are read and converted.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace cryoatlas::cli {

/// A new, empty samples document for the source `name` with content hash `hash`.
nlohmann::json emptySamplesFile(const std::string& name, const std::string& hash);

/// Reads and checks a samples file: the format tag, the source's name and hash (strings),
/// "outlines" (each {"axis": x|y|z, "slice": integer >= 0, "polygon": [[u, v], ...]}) and
/// "samples" (each three integers 0..255); a format-1 file comes back as format 2. Throws
/// InputError naming the file and the field.
nlohmann::json readSamplesFile(const std::string& path);

}  // namespace cryoatlas::cli
