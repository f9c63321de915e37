// The JSON Schemas of the documents users write: recipe.schema.json (format 2; format 1 in
// recipe-1.schema.json, read only), entry.schema.json, scene.schema.json and path.schema.json,
// embedded at build time from the files in this folder.
#pragma once

#include <string_view>

namespace cryoatlas::schema {

/// schema/recipe.schema.json: format "cryoatlas-recipe-2", an ordered list of steps.
std::string_view recipeSchema();
/// schema/recipe-1.schema.json: format "cryoatlas-recipe-1", the fixed pipeline; read only, and
/// converted to format 2 by migrateRecipe (schema/recipe_migration.h).
std::string_view recipeFormat1Schema();
/// schema/entry.schema.json: an entry version's metadata (name, kind, ontology, partOf, tags,
/// message), format "cryoatlas-entry-1".
std::string_view entrySchema();
/// schema/scene.schema.json: what to render and how (render/scene.h), format
/// "cryoatlas-scene-1".
std::string_view sceneSchema();
/// schema/path.schema.json: a camera path for a fly-through (render/camera_path.h), format
/// "cryoatlas-path-1".
std::string_view pathSchema();
/// schema/api.schema.json: the HTTP API's request bodies, one definition each (schema/api.md).
std::string_view apiSchema();

}  // namespace cryoatlas::schema
