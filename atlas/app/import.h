// Importing a label volume made elsewhere (3D Slicer .seg.nrrd, NRRD, NIfTI or MetaImage) on the
// grid of a source as entries: one per segment (seg.nrrd) or label value. Names: the segments'
// names, else the given names (one per label value, in ascending order), else label_<v>. Each
// entry's recipe classifies with the imported label, which pins the file by path and SHA-256 and
// names the layer and label value, so a commit and every replay re-read the file and refuse it
// once it has changed. Everything is checked (grid, names, labels present) before the first
// commit, so bad input changes nothing in the atlas.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/app/commit.h"
#include "atlas/app/execution.h"
#include "store/atlas.h"

namespace cryoatlas::app {

struct ImportRequest {
    std::string file, source, message;
    std::vector<std::string> names;  ///< empty, or one per segment
    std::optional<std::string> partOf;
    std::optional<std::vector<std::string>> tags;
};

struct ImportResult {
    std::string file, hash;
    std::vector<CommitOutcome> entries;
};
nlohmann::json toJson(const ImportResult& r);

ImportResult importLabels(store::Atlas& atlas, const ImportRequest& r, const Execution& exec);

}  // namespace cryoatlas::app
