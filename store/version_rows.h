// Internal to store: the columns of a version row and how they become a VersionRecord, shared by
// the commit path, the queries and verify so that a row is read in exactly one way.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "store/entry_record.h"
#include "store/sqlite.h"

namespace cryoatlas::store::rows {

/// SELECT list over "versions v JOIN entries e ON e.id = v.entry_id LEFT JOIN sources s ON
/// s.id = v.source_id"; the recipe is the last column so listings can leave it out.
inline constexpr const char* kVersionColumns =
    "v.id, e.name, v.version, v.kind, v.parent_version, s.name, v.dependencies, v.mask_hash, "
    "v.blob, v.voxels, v.volume_mm3, v.bounds_voxel, v.min_x, v.min_y, v.min_z, v.max_x, "
    "v.max_y, v.max_z, v.ontology, v.part_of, v.author, v.created_at, v.message, v.event_id";
inline constexpr const char* kVersionJoin =
    " FROM versions v JOIN entries e ON e.id = v.entry_id LEFT JOIN sources s ON s.id = "
    "v.source_id ";
inline constexpr int kRecipeColumn = 24;  ///< when ", v.recipe" follows kVersionColumns

/// Reads the current row (tags are filled by attachTags). Throws VerificationError for a damaged
/// row, naming it.
VersionRecord versionFromRow(const Statement& st, bool withRecipe);

/// Fills the tags of `versions` in one query.
void attachTags(Database& db, std::vector<VersionRecord>& versions);

}  // namespace cryoatlas::store::rows
