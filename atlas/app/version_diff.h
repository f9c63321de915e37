// What changed between two versions (of one entry, or of two): the recipes as JSON-patch
// operations (both recipes in the current format, so a format-1 version and its format-2
// successor differ only where their steps do), the metadata, and the voxels added and removed.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/core/mask.h"
#include "store/atlas.h"

namespace cryoatlas::app {

struct MetadataChange {
    std::string field;  ///< kind, ontology, partOf, tags
    std::string from, to;
};

struct VersionDiff {
    store::VersionRecord from, to;
    nlohmann::json fromRecipe, toRecipe;  ///< canonical (format 2), null for groups/tombstones
    nlohmann::json recipePatch;           ///< RFC 6902 operations from -> to
    std::vector<MetadataChange> metadata;
    std::optional<MaskDelta> voxels;      ///< when both are masks
};
nlohmann::json toJson(const VersionDiff& d);

/// The diff of `a` -> `b`. UsageError when both are masks on different grids.
VersionDiff diffVersions(const store::Atlas& atlas, const store::VersionRef& a,
                         const store::VersionRef& b);

}  // namespace cryoatlas::app
