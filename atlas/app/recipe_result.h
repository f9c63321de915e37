// A recipe run's result as JSON, the same for every front end: the mask's hash and statistics,
// the components before the choice, how many steps ran, and each step's time, voxels and mm^3
// (`segment --json`, the API's run jobs).
#pragma once

#include <nlohmann/json.hpp>

#include "segment/recipe_runner.h"

namespace cryoatlas::app {

nlohmann::json toJson(const segment::RecipeResult& r);

}  // namespace cryoatlas::app
