#include "atlas/app/commit.h"


#include "atlas/app/atlas_resolver.h"
#include "atlas/core/stopwatch.h"
#include "segment/recipe_runner.h"

namespace cryoatlas::app {

nlohmann::json toJson(const CommitOutcome& c) {
    nlohmann::json doc = store::versionToJson(c.version);
    doc.erase("recipe");
    doc["seconds"] = c.seconds;
    return doc;
}

std::vector<store::VersionRef> dependencyVersions(const segment::Recipe& recipe) {
    std::vector<store::VersionRef> out;
    for (const segment::EntryRef& e : segment::recipeDependencies(recipe))
        out.push_back({e.name, e.version});
    return out;
}

segment::SlabRunOptions slabRunOptions(const store::Atlas& atlas, int64_t depth,
                                       const Execution& exec) {
    segment::SlabRunOptions o;
    o.slabDepth = depth;
    o.scratchDir = atlas.blobs().tempDir();
    o.progress = &exec.progress();
    return o;
}

CommitOutcome commitRecipe(store::Atlas& atlas, segment::Recipe recipe, store::CommitRequest rq,
                           const Execution& exec, AtlasResolver* shared, int64_t slabDepth,
                           Ranks* ranks) {
    const Stopwatch t0;
    store::validateRequest(rq, store::VersionKind::Mask);
    std::optional<AtlasResolver> own;
    AtlasResolver& resolver = shared ? *shared : own.emplace(atlas);
    const bool byProcesses = ranks && ranks->size() > 1;
    if (byProcesses && slabDepth == 0) slabDepth = 64;
    if (slabDepth > 0) {
        rq.source = recipe.source.name;
        segment::SlabRunOptions options = slabRunOptions(atlas, slabDepth, exec);
        options.ranks = ranks;
        CommitOutcome out;
        if (byProcesses && ranks->rank() != 0) {
            // This process's part goes to rank 0, which writes the blob and the catalog.
            exec.run([&] { segment::runRecipeBySlabs(recipe, resolver, nullptr, options); });
            agree(*ranks, {});  // rank 0's commit, or its failure
            out.seconds = t0.seconds();
            return out;
        }
        bool ran = false;  // the run's own collectives are behind: a failure now is rank 0's alone
        try {
            out.version = exec.run([&] {
                return atlas.commitMaskRows(rq, [&](const MaskRowsSink& sink, store::CommitRequest& req) {
                    const segment::RecipeResult r =
                        segment::runRecipeBySlabs(recipe, resolver, sink, options);
                    ran = true;
                    exec.checkCancelled();
                    segment::recordFits(recipe, r);
                    req.recipe = segment::toJson(recipe);
                    req.dependencies = dependencyVersions(recipe);
                });
            });
        } catch (...) {
            if (!byProcesses || !ran) throw;
            agree(*ranks, {}, std::current_exception());
        }
        if (byProcesses) agree(*ranks, {});
        out.seconds = t0.seconds();
        return out;
    }
    segment::RunOptions options;
    options.progress = &exec.progress();
    const segment::RecipeResult r =
        exec.run([&] { return segment::runRecipe(recipe, resolver, options); });
    exec.checkCancelled();
    segment::recordFits(recipe, r);
    rq.source = recipe.source.name;
    rq.recipe = segment::toJson(recipe);
    rq.dependencies = dependencyVersions(recipe);
    CommitOutcome out;
    out.version = exec.run([&] { return atlas.commitMask(rq, r.mask); });
    out.seconds = t0.seconds();
    return out;
}

}  // namespace cryoatlas::app
