// Recipe format migration, as the catalog's migrations (catalog_schema.h): each format change is
// one pure function from a document of the old format to the next, applied on load. Format 1
// (recipe-1.schema.json) was a fixed pipeline: classifier, region, morphology, components,
// logical operations, slice edits, in that order. Format 2 (recipe.schema.json) is an ordered list
// of steps, so a format-1 recipe becomes exactly that pipeline written as steps:
//   classify (mode replace) -> region -> erode/dilate/open/close... -> components -> logical...
//   -> edit (a z-slice polygon) ...
// Every step of the list computes what the fixed pipeline computed at that point (a classifier
// restricted to the region box equals the classification intersected with the box), so a
// committed format-1 version replays bit for bit from its migrated form. Stored recipes are never
// rewritten: versions are immutable, and the migration runs each time one is read.
#pragma once

#include <nlohmann/json.hpp>

namespace cryoatlas::schema {

/// The recipe format versions this build reads: 1 and 2 (the current one).
inline constexpr int kRecipeFormat = 2;

/// The format number of a recipe document ("cryoatlas-recipe-N"), or 0 when it has none.
int recipeFormatOf(const nlohmann::json& document);

/// A format-1 recipe (already valid against recipe-1.schema.json) as format 2. Fields the
/// conversion does not know are left out (the schema admits none). Pure.
nlohmann::json migrateRecipe1To2(const nlohmann::json& format1);

}  // namespace cryoatlas::schema
