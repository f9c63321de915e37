// cryoatlas show ATLAS NAME[@V] [--recipe]: everything recorded about one version, with its
// recipe's steps; --recipe prints only its recipe in the current format (2; a version committed
// with format 1 is shown converted), with the fitted ellipsoids, ready to edit and commit again.
#include "atlas/cli/context.h"
#include "atlas/cli/entry_text.h"
#include "segment/recipe.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

namespace {

/// The recipe's steps, one line each, and for every entry it uses on another source's grid, that
/// it is resampled.
std::string stepsBlock(const store::Atlas& atlas, const store::VersionRecord& v,
                       const segment::Recipe& recipe) {
    std::string s = "  recipe    format " + std::to_string(recipe.readFormat) +
                    (recipe.readFormat == 1 ? " (shown as format 2)" : "") + ", " +
                    std::to_string(recipe.steps.size()) + " step(s)\n";
    for (size_t i = 0; i < recipe.steps.size(); ++i)
        s += "    [" + std::to_string(i) + "] " + segment::describeStep(recipe.steps[i]) + "\n";
    for (const auto& d : v.dependencies) {
        const store::VersionRecord dep = atlas.version(d);
        if (dep.kind == store::VersionKind::Mask && dep.source != v.source)
            s += "  note      " + dep.ref() + " lies on source '" + dep.source +
                 "': resampled onto '" + v.source +
                 "' through world coordinates, nearest neighbour at voxel centres\n";
    }
    return s;
}

}  // namespace

void addShowCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string atlas, ref;
        bool recipe = false;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand("show", "show one entry version (NAME: the newest)");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("entry", o->ref, "NAME or NAME@VERSION")->required();
    cmd->add_flag("--recipe", o->recipe, "print only the recipe JSON (format 2)");
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] {
        const store::Atlas atlas = store::Atlas::openForReading(o->atlas);
        const store::VersionRecord v = atlas.version(store::parseVersionRef(o->ref));
        if (v.recipe.is_null()) {
            if (o->recipe)
                throw UsageError(v.ref() + " is a " + std::string(versionKindName(v.kind)) +
                                 " and has no recipe");
            const std::string block = versionBlock(v);
            ctx.result(store::versionToJson(v), block.substr(0, block.size() - 1));
            return;
        }
        const segment::Recipe recipe = segment::recipeFromJson(v.recipe, "recipe of " + v.ref());
        const nlohmann::json current = segment::toJson(recipe);
        if (o->recipe) {
            ctx.result(current, current.dump(2));
            return;
        }
        nlohmann::json doc = store::versionToJson(v);
        doc["recipe"] = current;
        doc["recipeFormat"] = recipe.readFormat;
        const std::string block = versionBlock(v) + stepsBlock(atlas, v, recipe);
        ctx.result(doc, block.substr(0, block.size() - 1));
    });
}

}  // namespace cryoatlas::cli
