#include "atlas/app/replay.h"

#include "atlas/app/atlas_resolver.h"
#include "atlas/app/commit.h"
#include "segment/recipe.h"
#include "segment/recipe_runner.h"

namespace cryoatlas::app {

nlohmann::json toJson(const ReplaySummary& s) {
    nlohmann::json doc = {{"versions", nlohmann::json::array()}};
    for (const auto& r : s.outcomes) {
        nlohmann::json j = {{"entry", r.version.entry},        {"version", r.version.version},
                            {"matched", r.matched},            {"requested", r.requested},
                            {"recordedHash", r.version.maskHash}, {"recomputedHash", r.recomputedHash},
                            {"seconds", r.seconds}};
        if (!r.matched) {
            j["added"] = r.added;
            j["removed"] = r.removed;
        }
        if (!r.error.empty()) j["error"] = r.error;
        doc["versions"].push_back(j);
    }
    doc["matched"] = s.matched;
    doc["mismatched"] = s.total - s.matched;
    return doc;
}

ReplaySummary replayAtlas(const store::Atlas& atlas, const std::vector<store::VersionRef>& targets,
                          const Execution& exec,
                          const std::function<void(const store::ReplayOutcome&)>& onOutcome,
                          int64_t slabDepth) {
    const store::DependencyMasks* current = nullptr;
    AtlasResolver resolver(
        atlas,
        [&current](const segment::EntryRef& e) -> const Mask& { return (*current)({e.name, e.version}); },
        true);
    auto recompute = [&](const store::VersionRecord& v, const store::DependencyMasks& deps) {
        exec.checkCancelled();
        current = &deps;
        const segment::Recipe recipe = segment::recipeFromJson(v.recipe, "recipe of " + v.ref());
        if (slabDepth == 0) return segment::runRecipe(recipe, resolver).mask;
        // A mask that a later version uses, put together from its slabs: the source is still
        // read by slabs, never whole.
        const store::SourceRecord src = atlas.source(recipe.source.name);
        Mask mask(src.dims, src.geometry);
        segment::SlabRunOptions o = slabRunOptions(atlas, slabDepth, exec);
        o.progress = nullptr;  // exec's progress counts versions
        segment::runRecipeBySlabs(
            recipe, resolver,
            [&](const Mask& rows, int64_t z0) { setMaskRows(mask, rows, z0); },
            o);
        return mask;
    };
    store::RecomputeHash bySlabs;
    if (slabDepth > 0)
        bySlabs = [&](const store::VersionRecord& v, const store::DependencyMasks& deps) {
            exec.checkCancelled();
            current = &deps;
            const segment::Recipe recipe = segment::recipeFromJson(v.recipe, "recipe of " + v.ref());
            segment::SlabRunOptions o = slabRunOptions(atlas, slabDepth, exec);
            o.progress = nullptr;  // exec's progress counts versions
            return segment::runRecipeBySlabs(recipe, resolver, nullptr, o).hash;
        };
    ReplaySummary s;
    s.outcomes = exec.run([&] {
        return store::replay(
            atlas, targets, recompute,
            [&](const store::ReplayOutcome& r) {
                exec.progress().advance();
                if (onOutcome) onOutcome(r);
            },
            bySlabs);
    });
    for (const auto& r : s.outcomes) {
        ++s.total;
        s.matched += r.matched;
    }
    return s;
}

}  // namespace cryoatlas::app
