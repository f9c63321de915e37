// The example recipes and scenes of examples/phantom/, embedded at build time so that `cryoatlas
// demo` needs nothing but the binary. The recipes pin the default phantom's content hashes; the
// scenes name the entries the demo commits.
#pragma once

#include <string_view>
#include <vector>

namespace cryoatlas::app {

struct EmbeddedExample {
    std::string_view name;  ///< the file's stem: "kidney_left" for kidney_left.recipe.json
    std::string_view json;
};

/// examples/phantom/*.recipe.json, in file-name order.
const std::vector<EmbeddedExample>& demoRecipes();

/// examples/phantom/*.scene.json, in file-name order.
const std::vector<EmbeddedExample>& demoScenes();

}  // namespace cryoatlas::app
