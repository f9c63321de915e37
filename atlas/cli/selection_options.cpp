#include "atlas/cli/selection_options.h"

#include "atlas/cli/context.h"
#include "atlas/core/text.h"

namespace cryoatlas::cli {

void addQueryOptions(CLI::App& cmd, SelectionFlags& f, bool deleted, const std::string& group) {
    std::vector<CLI::Option*> added = {
        cmd.add_option("--glob", f.glob, "entries whose names match this shell glob, 'kidney_*'"),
        listOption(cmd.add_option("--tag", f.tags, "entries with this tag (repeat: all of them)")),
        cmd.add_option("--ontology", f.ontology, "entries with this ontology id"),
        cmd.add_option("--under", f.under,
                       "this entry or group and what is (transitively) part of it"),
        cmd.add_option("--overlaps", f.overlaps,
                       "masks whose bounds meet this box: minX,minY,minZ,maxX,maxY,maxZ (mm)"),
        cmd.add_option("--as-of", f.asOf,
                       "the atlas as it was after this event number or UTC time "
                       "(2026-12-12T13:15:00Z)"),
    };
    if (deleted) added.push_back(cmd.add_flag("--deleted", f.deleted, "also deleted entries"));
    if (!group.empty())
        for (auto* o : added) o->group(group);
}

app::Selection selectionOf(const SelectionFlags& f, bool queryAlways) {
    app::Selection s;
    for (const auto& list : f.entries)
        for (const auto& piece : text::split(list, ",")) {
            const std::string ref(text::trim(piece));
            if (!ref.empty()) s.entries.push_back(store::parseVersionRef(ref));
        }
    if (queryAlways || f.anyQuery()) {
        store::EntryQuery q;
        q.nameGlob = f.glob;
        q.tags = f.tags;
        q.ontology = f.ontology;
        q.under = f.under;
        if (!f.overlaps.empty()) q.overlaps = store::parseWorldBox(f.overlaps);
        q.includeDeleted = f.deleted;
        s.query = q;
        s.asOf = f.asOf;
    }
    return s;
}

}  // namespace cryoatlas::cli
