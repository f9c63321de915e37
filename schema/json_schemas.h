// The JSON Schemas of the documents users write: recipe.schema.json (and later scenes and
// entries), embedded at build time from the files in this folder.
#pragma once

#include <string_view>

namespace cryoatlas::schema {

/// schema/recipe.schema.json: format "cryoatlas-recipe-1".
std::string_view recipeSchema();

}  // namespace cryoatlas::schema
