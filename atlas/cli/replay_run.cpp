#include "atlas/cli/replay_run.h"

#include <cstdio>

#include "atlas/cli/atlas_resolver.h"
#include "segment/recipe.h"

namespace cryoatlas::cli {

ReplaySummary replayAtlas(const store::Atlas& atlas, const std::vector<store::VersionRef>& targets,
                          const std::function<void(const std::string&)>& onLine) {
    const store::DependencyMasks* current = nullptr;
    AtlasResolver resolver(
        atlas, [&current](const segment::EntryRef& e) { return Mask((*current)({e.name, e.version})); },
        true);
    auto recompute = [&](const store::VersionRecord& v, const store::DependencyMasks& deps) {
        current = &deps;
        const segment::Recipe recipe = segment::recipeFromJson(v.recipe, "recipe of " + v.ref());
        return segment::runRecipe(recipe, resolver).mask;
    };
    auto report = [&](const store::ReplayOutcome& r) {
        if (!onLine) return;
        char line[512];
        if (r.matched)
            std::snprintf(line, sizeof line, "  ok        %-28s %8.0f ms", r.version.ref().c_str(),
                          r.seconds * 1e3);
        else if (!r.error.empty())
            std::snprintf(line, sizeof line, "  FAILED    %-28s %s", r.version.ref().c_str(),
                          r.error.c_str());
        else
            std::snprintf(line, sizeof line,
                          "  MISMATCH  %-28s +%lld -%lld voxels (recomputed %s..., recorded %s...)",
                          r.version.ref().c_str(), static_cast<long long>(r.added),
                          static_cast<long long>(r.removed), r.recomputedHash.substr(0, 12).c_str(),
                          r.version.maskHash.substr(0, 12).c_str());
        onLine(line);
    };
    ReplaySummary s;
    s.outcomes = store::replay(atlas, targets, recompute, report);
    s.doc = {{"versions", nlohmann::json::array()}};
    for (const auto& r : s.outcomes) {
        ++s.total;
        s.matched += r.matched;
        nlohmann::json j = {{"entry", r.version.entry},        {"version", r.version.version},
                            {"matched", r.matched},            {"requested", r.requested},
                            {"recordedHash", r.version.maskHash}, {"recomputedHash", r.recomputedHash},
                            {"seconds", r.seconds}};
        if (!r.matched) {
            j["added"] = r.added;
            j["removed"] = r.removed;
        }
        if (!r.error.empty()) j["error"] = r.error;
        s.doc["versions"].push_back(j);
    }
    s.doc["matched"] = s.matched;
    s.doc["mismatched"] = s.total - s.matched;
    s.text = "replayed " + std::to_string(s.total) + " version(s): " + std::to_string(s.matched) +
             " bit-identical, " + std::to_string(s.total - s.matched) + " differ";
    return s;
}

}  // namespace cryoatlas::cli
