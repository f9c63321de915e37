// cryoatlas import ATLAS FILE --source NAME [--name N]... [--parent P] [--tag T]... [-m MSG]
// Turns a label volume made elsewhere (3D Slicer .seg.nrrd, NRRD, NIfTI or MetaImage) on the grid of source
// NAME into entries: one per segment (seg.nrrd) or label value. Names: the segments' names, else
// --name (one per label value, in ascending order), else label_<v>. Each entry's recipe has the
// classifier kind "imported", which pins the file by path and SHA-256 and names the layer and
// label value, so a commit and every replay re-read the file and refuse it once it has changed.
// Everything is checked (grid, names, labels present) before the first commit, so bad input
// changes nothing in the atlas.
#include "atlas/app/import.h"
#include "atlas/cli/context.h"
#include "atlas/cli/entry_text.h"

namespace cryoatlas::cli {

namespace {

struct ImportOptions {
    std::string atlas, file, source, message, parent;
    std::vector<std::string> names, tags;
    CLI::Option *parentOpt = nullptr, *tagOpt = nullptr;
};

void run(const ImportOptions& o, Context& ctx) {
    app::ImportRequest rq{o.file, o.source, o.message, o.names, std::nullopt, std::nullopt};
    if (o.parentOpt->count()) rq.partOf = o.parent;
    if (o.tagOpt->count()) rq.tags = o.tags;
    store::Atlas atlas = store::Atlas::open(o.atlas);
    const app::ImportResult r = app::importLabels(atlas, rq, ctx.execution());
    nlohmann::json doc = app::toJson(r);
    doc["atlas"] = o.atlas;
    std::string text;
    for (const auto& c : r.entries)
        text += (text.empty() ? "" : "\n") + ("imported " + versionLine(c.version));
    ctx.result(doc, text);
}

}  // namespace

void addImportCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<ImportOptions>();
    auto* cmd = app.add_subcommand(
        "import",
        "record the segments of a .seg.nrrd, NRRD, NIfTI or MetaImage label volume on a source's "
        "grid as entries");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("file", o->file, "FILE.seg.nrrd, .nrrd, .nhdr, .nii, .nii.gz, .mhd or .mha")->required();
    cmd->add_option("--source", o->source, "the source whose grid the file is on")->required();
    listOption(cmd->add_option("--name", o->names,
                               "entry names, one per segment or label value in order (default: "
                               "the segment names, else label_<v>)"));
    cmd->add_option("-m,--message", o->message, "what was imported and why");
    o->parentOpt = cmd->add_option("--parent", o->parent, "the entry or group they are part of");
    o->tagOpt =
        listOption(cmd->add_option("--tag", o->tags, "a tag for every imported entry (repeat)"));
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] { run(*o, ctx); });
}

}  // namespace cryoatlas::cli
