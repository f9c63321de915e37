#include "atlas/server/request_recipe.h"

#include "atlas/core/error.h"
#include "atlas/server/api_error.h"

namespace cryoatlas::server {

segment::Recipe recipeOfRequest(const nlohmann::json& j) {
    segment::Recipe r;
    try {
        r = segment::recipeFromJson(j, "recipe");
    } catch (const InputError& e) {
        // A pointer into the recipe is one into the request, under /recipe.
        if (e.field().empty() || e.field().front() != '/') throw;
        throw InputError(e.what(), "/recipe" + e.field(), e.suggestion());
    }
    for (size_t i = 0; i < r.steps.size(); ++i)
        if (const auto* c = std::get_if<segment::ClassifyStep>(&r.steps[i]);
            c && c->kind == segment::ClassifyStep::Kind::Imported)
            throw HttpError{400,
                            "recipe: steps[" + std::to_string(i) +
                                "] (classify) imports a label file by path; the API reads no file "
                                "a request names (import it with 'cryoatlas import')",
                            "recipe/steps/" + std::to_string(i) + "/imported"};
    return r;
}

}  // namespace cryoatlas::server
