// cryoatlas replay ATLAS [NAME[@V]...] [--threads N]
// Recomputes entry versions (all of them by default) from the raw sources, whose voxels are
// hashed again, and their recorded recipes, including the entries they use at their pinned
// versions, and compares each mask's hash with the recorded one. Every mismatch is reported with
// its voxel difference; any mismatch makes the exit status 3.
#include <cstdio>

#include "atlas/cli/atlas_resolver.h"
#include "atlas/cli/context.h"
#include "atlas/core/error.h"
#include "segment/recipe.h"
#include "store/replay.h"

namespace cryoatlas::cli {

void addReplayCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string atlas;
        std::vector<std::string> refs;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand(
        "replay", "recompute entry versions from the raw data and check them bit for bit");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("entries", o->refs, "NAME (all its versions) or NAME@V; default: everything");
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] {
        ctx.applyThreads();
        const store::Atlas atlas = store::Atlas::open(o->atlas);
        std::vector<store::VersionRef> targets;
        for (const auto& r : o->refs) targets.push_back(store::parseVersionRef(r));

        const store::DependencyMasks* current = nullptr;
        AtlasResolver resolver(
            atlas,
            [&current](const segment::EntryRef& e) { return Mask((*current)({e.name, e.version})); },
            true);
        auto recompute = [&](const store::VersionRecord& v, const store::DependencyMasks& deps) {
            current = &deps;
            const segment::Recipe recipe = segment::recipeFromJson(v.recipe, "recipe of " + v.ref());
            return segment::runRecipe(recipe, resolver).mask;
        };
        int64_t matched = 0, total = 0;
        nlohmann::json doc = {{"atlas", o->atlas}, {"versions", nlohmann::json::array()}};
        std::string text;
        const auto outcomes = store::replay(atlas, targets, recompute, [&](const store::ReplayOutcome& r) {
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
            if (!ctx.json) ctx.info(line);
        });
        for (const auto& r : outcomes) {
            ++total;
            matched += r.matched;
            nlohmann::json j = {{"entry", r.version.entry}, {"version", r.version.version},
                                {"matched", r.matched}, {"requested", r.requested},
                                {"recordedHash", r.version.maskHash},
                                {"recomputedHash", r.recomputedHash}, {"seconds", r.seconds}};
            if (!r.matched) {
                j["added"] = r.added;
                j["removed"] = r.removed;
            }
            if (!r.error.empty()) j["error"] = r.error;
            doc["versions"].push_back(j);
        }
        doc["matched"] = matched;
        doc["mismatched"] = total - matched;
        text = "replayed " + std::to_string(total) + " version(s): " + std::to_string(matched) +
               " bit-identical, " + std::to_string(total - matched) + " differ";
        ctx.result(doc, text);
        if (matched != total)
            throw VerificationError("replay: " + std::to_string(total - matched) + " of " +
                                    std::to_string(total) + " version(s) did not reproduce");
    });
}

}  // namespace cryoatlas::cli
