// cryoatlas ls ATLAS [GLOB] [--tag T...] [--ontology ID] [--under NAME] [--overlaps BOX]
//              [--as-of TIME|EVENT] [--deleted]
// The newest version of each matching entry: how teachers pick organ subsets, and how anyone
// sees the atlas as it stood at a past time or event.
#include "atlas/cli/context.h"
#include "atlas/cli/entry_text.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

void addLsCommand(CLI::App& app, Context& ctx) {
    struct Options {
        std::string atlas, glob, overlaps, asOf;
        store::EntryQuery query;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = app.add_subcommand("ls", "list entries (the newest version of each)");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("glob", o->query.nameGlob, "entry names, as a shell glob: 'kidney_*'");
    listOption(cmd->add_option("--tag", o->query.tags, "only entries with this tag (repeat: all of them)"));
    cmd->add_option("--ontology", o->query.ontology, "only entries with this ontology id");
    cmd->add_option("--under", o->query.under,
                    "only this entry or group and what is (transitively) part of it");
    cmd->add_option("--overlaps", o->overlaps,
                    "only masks whose bounds meet this box: minX,minY,minZ,maxX,maxY,maxZ (mm)");
    cmd->add_option("--as-of", o->asOf,
                    "the atlas as it was after this event number or UTC time "
                    "(2026-12-12T13:15:00Z)");
    cmd->add_flag("--deleted", o->query.includeDeleted, "also list deleted entries");
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] {
        const store::Atlas atlas = store::Atlas::open(o->atlas);
        store::EntryQuery q = o->query;
        if (!o->overlaps.empty()) q.overlaps = store::parseWorldBox(o->overlaps);
        if (!o->asOf.empty()) q.asOfEvent = atlas.resolveAsOf(o->asOf);
        const auto found = atlas.query(q);
        nlohmann::json doc = {{"atlas", o->atlas}, {"entries", nlohmann::json::array()}};
        if (q.asOfEvent) doc["asOfEvent"] = *q.asOfEvent;
        std::string text;
        for (const auto& v : found) {
            doc["entries"].push_back(store::versionToJson(v));
            text += versionLine(v) + "\n";
        }
        text += std::to_string(found.size()) + " entr" + (found.size() == 1 ? "y" : "ies");
        if (q.asOfEvent) text += " as of event " + std::to_string(*q.asOfEvent);
        ctx.result(doc, text);
    });
}

}  // namespace cryoatlas::cli
