// A recipe that arrives in a request: parsed and checked as every recipe is (format 1 or 2, the
// schema, the step checks), and refused when a step would make the server read a file a client
// named (an imported label names a path): the API reads only what the atlas holds.
#pragma once

#include <nlohmann/json.hpp>

#include "segment/recipe.h"

namespace cryoatlas::server {

/// HttpError 400 / InputError for a recipe the API does not run.
segment::Recipe recipeOfRequest(const nlohmann::json& recipe);

}  // namespace cryoatlas::server
