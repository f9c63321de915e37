#include "atlas/cli/entry_options.h"

#include "atlas/cli/context.h"

namespace cryoatlas::cli {

store::CommitRequest EntryOptions::request() const {
    store::CommitRequest r;
    r.entry = name;
    r.message = message;
    if (ontologyOpt && ontologyOpt->count()) r.ontology = ontology;
    if (parentOpt && parentOpt->count()) r.partOf = parent;
    if (tagOpt && tagOpt->count()) r.tags = tags;
    if (noTags) r.tags = std::vector<std::string>{};
    if (expectVersion >= 0) r.expectVersion = expectVersion;
    return r;
}

void addEntryOptions(CLI::App& cmd, EntryOptions& o, bool metadata, bool positionalName) {
    cmd.add_option("atlas", o.atlas, "atlas directory")->required();
    if (positionalName)
        cmd.add_option("name", o.name, "entry name")->required();
    else
        cmd.add_option("--name", o.name, "entry name (letters, digits, _ - .)")->required();
    cmd.add_option("-m,--message", o.message, "what changed and why");
    cmd.add_option("--expect-version", o.expectVersion,
                   "fail with a conflict unless the entry's newest version is this one (0: the "
                   "entry must be new)")
        ->check(CLI::NonNegativeNumber);
    if (!metadata) return;
    o.ontologyOpt = cmd.add_option("--ontology", o.ontology,
                                   "ontology id, such as FMA:7203 (default: as the previous "
                                   "version; \"\" clears it)");
    o.parentOpt = cmd.add_option("--parent", o.parent,
                                 "the entry or group this one is part of (default: as the "
                                 "previous version; \"\" clears it)");
    o.tagOpt = listOption(cmd.add_option(
        "--tag", o.tags, "a tag (repeat for several; default: the previous version's tags)"));
    o.noTagsOpt = cmd.add_flag("--no-tags", o.noTags, "record no tags")->excludes(o.tagOpt);
}

}  // namespace cryoatlas::cli
