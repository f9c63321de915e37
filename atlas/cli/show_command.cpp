// cryoatlas show ATLAS NAME[@V] [--recipe]: everything recorded about one version; --recipe
// prints only its recipe (with the fitted ellipsoids), ready to edit and commit again.
#include "atlas/cli/context.h"
#include "atlas/cli/entry_text.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

void addShowCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string atlas, ref;
        bool recipe = false;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand("show", "show one entry version (NAME: the newest)");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("entry", o->ref, "NAME or NAME@VERSION")->required();
    cmd->add_flag("--recipe", o->recipe, "print only the recipe JSON");
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] {
        const store::Atlas atlas = store::Atlas::open(o->atlas);
        const store::VersionRecord v = atlas.version(store::parseVersionRef(o->ref));
        if (o->recipe) {
            if (v.recipe.is_null())
                throw UsageError(v.ref() + " is a " + std::string(versionKindName(v.kind)) +
                                 " and has no recipe");
            ctx.result(v.recipe, v.recipe.dump(2));
            return;
        }
        ctx.result(store::versionToJson(v), versionBlock(v).substr(0, versionBlock(v).size() - 1));
    });
}

}  // namespace cryoatlas::cli
