// The example recipes of examples/phantom/, embedded at build time so that `cryoatlas demo`
// needs nothing but the binary. They pin the default phantom's RGB content hash.
#pragma once

#include <string_view>
#include <vector>

namespace cryoatlas::cli {

struct EmbeddedRecipe {
    std::string_view name;  ///< the file's stem: "kidney_left"
    std::string_view json;
};

/// In file-name order.
const std::vector<EmbeddedRecipe>& demoRecipes();

}  // namespace cryoatlas::cli
