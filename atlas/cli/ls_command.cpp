// cryoatlas ls ATLAS [GLOB] [--glob G] [--tag T...] [--ontology ID] [--under NAME]
//              [--overlaps BOX] [--as-of TIME|EVENT] [--deleted]
// The newest version of each matching entry: how teachers pick organ subsets, and how anyone
// sees the atlas as it stood at a past time or event. The flags are the selection flags of every
// command (selection_options.h); the positional GLOB is --glob's older spelling.
#include "atlas/cli/context.h"
#include "atlas/cli/entry_text.h"
#include "atlas/cli/selection_options.h"
#include "atlas/core/error.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

void addLsCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string atlas, positionalGlob;
        SelectionFlags select;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand("ls", "list entries (the newest version of each)");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("glob", o->positionalGlob, "entry names, as a shell glob (the same as --glob)");
    addQueryOptions(*cmd, o->select, true);
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] {
        SelectionFlags f = o->select;
        if (!o->positionalGlob.empty()) {
            if (!f.glob.empty()) throw UsageError("give the name glob once: GLOB or --glob");
            f.glob = o->positionalGlob;
        }
        const store::Atlas atlas = store::Atlas::openForReading(o->atlas);
        const app::Selection s = selectionOf(f, true);
        const auto found = app::resolveSelection(atlas, s, app::SelectionUse::AnyKind);
        std::optional<int64_t> asOf;
        if (!s.asOf.empty()) asOf = atlas.resolveAsOf(s.asOf);
        // Only the form that is printed is built: for a thousand entries the unused JSON
        // document cost more than the query.
        nlohmann::json doc;
        std::string text;
        if (ctx.json) {
            doc = {{"atlas", o->atlas}, {"entries", nlohmann::json::array()}};
            if (asOf) doc["asOfEvent"] = *asOf;
            for (const auto& v : found) doc["entries"].push_back(store::versionToJson(v));
        } else {
            for (const auto& v : found) text += versionLine(v) + "\n";
            text += std::to_string(found.size()) + " entr" + (found.size() == 1 ? "y" : "ies");
            if (asOf) text += " as of event " + std::to_string(*asOf);
        }
        ctx.result(doc, text);
    });
}

}  // namespace cryoatlas::cli
