// Recording entry versions: commit (a mask from a recipe), group (a part-of node) and rm (a
// tombstone).
// cryoatlas commit ATLAS --recipe R.json --name NAME [--ontology ID] [--parent NAME] [--tag T...]
//                  [-m MSG] [--expect-version V] [--slabs N]
// (and under mpirun, `cryoatlas-mpi commit` with the same options: the run by slabs shared by
// the job's processes, rank 0 writing the blob and the catalog)
// Runs the recipe against the atlas's sources (and the entries it uses, at their pinned
// versions), then records the mask as a new immutable version of NAME. The recipe is stored with
// the ellipsoids its outlines gave, so a replay checks the fit as well as the mask.
#include "atlas/app/commit.h"
#include "atlas/cli/context.h"
#include "atlas/cli/entry_options.h"
#include "atlas/cli/entry_text.h"
#include "segment/recipe.h"

namespace cryoatlas::cli {

namespace {

struct CommitOptions : EntryOptions {
    std::string recipe;
    int64_t slabs = 0;
};

void run(const CommitOptions& o, Context& ctx) {
    const segment::Recipe recipe = segment::readRecipe(o.recipe);
    store::Atlas atlas = store::Atlas::open(o.atlas);
    const app::CommitOutcome c =
        app::commitRecipe(atlas, recipe, o.request(), ctx.execution(), nullptr, o.slabs, ctx.ranks);
    char tail[96];
    std::snprintf(tail, sizeof tail, "\n  hash %s, %.0f ms", c.version.maskHash.substr(0, 16).c_str(),
                  c.seconds * 1e3);
    ctx.result(app::toJson(c), "committed " + versionLine(c.version) + tail);
}

}  // namespace

void addCommitCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<CommitOptions>();
    auto* cmd = app.add_subcommand("commit", "run a recipe and record its mask as a new version");
    cmd->add_option("--recipe", o->recipe, "recipe JSON (schema/recipe.schema.json)")->required();
    cmd->add_option("--slabs", o->slabs,
                    "run by z-slabs of N slices, the source read in place and the mask never held "
                    "whole (sources larger than memory); the version is the same")
        ->check(CLI::Range(int64_t(1), int64_t(1) << 20));
    addEntryOptions(*cmd, *o, true, false);
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] { run(*o, ctx); });
}

void addGroupCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<EntryOptions>();
    auto* cmd = app.add_subcommand(
        "group", "record a part-of node without a mask, such as digestive-system");
    addEntryOptions(*cmd, *o, true, true);
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] {
        store::Atlas atlas = store::Atlas::open(o->atlas);
        const store::VersionRecord v = atlas.commitGroup(o->request());
        ctx.result(store::versionToJson(v), "recorded " + versionLine(v));
    });
}

void addRemoveCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<EntryOptions>();
    auto* cmd = app.add_subcommand(
        "rm", "delete an entry: record a tombstone version (its history stays)");
    addEntryOptions(*cmd, *o, false, true);
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] {
        store::Atlas atlas = store::Atlas::open(o->atlas);
        const store::VersionRecord v = atlas.removeEntry(o->request());
        ctx.result(store::versionToJson(v), "deleted " + o->name + " (tombstone " + v.ref() +
                                                "); 'cryoatlas log' still shows its history");
    });
}

}  // namespace cryoatlas::cli
