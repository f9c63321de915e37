#include "atlas/cli/commit_run.h"

#include <chrono>

#include "atlas/cli/atlas_resolver.h"

namespace cryoatlas::cli {

CommitOutcome commitRecipe(store::Atlas& atlas, segment::Recipe recipe, store::CommitRequest rq) {
    AtlasResolver resolver(atlas);
    return commitRecipe(atlas, std::move(recipe), std::move(rq), resolver);
}

CommitOutcome commitRecipe(store::Atlas& atlas, segment::Recipe recipe, store::CommitRequest rq,
                           AtlasResolver& resolver) {
    const auto t0 = std::chrono::steady_clock::now();
    // A bad name or ontology id is refused before the recipe runs, not after.
    store::validateRequest(rq, store::VersionKind::Mask);
    const segment::RecipeResult r = segment::runRecipe(recipe, resolver);
    segment::recordFits(recipe, r);
    rq.source = recipe.source.name;
    rq.recipe = segment::toJson(recipe);
    rq.dependencies = dependencyVersions(recipe);
    CommitOutcome out;
    out.version = atlas.commitMask(rq, r.mask);
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

}  // namespace cryoatlas::cli
