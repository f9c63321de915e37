// cryoatlas import ATLAS FILE --source NAME [--name N]... [--parent P] [--tag T]... [-m MSG]
// Turns a label volume made elsewhere (3D Slicer .seg.nrrd, NRRD, NIfTI or MetaImage) on the grid of source
// NAME into entries: one per segment (seg.nrrd) or label value. Names: the segments' names, else
// --name (one per label value, in ascending order), else label_<v>. Each entry's recipe has the
// classifier kind "imported", which pins the file by path and SHA-256 and names the layer and
// label value, so a commit and every replay re-read the file and refuse it once it has changed.
// Everything is checked (grid, names, labels present) before the first commit, so bad input
// changes nothing in the atlas.
#include <filesystem>

#include "atlas/cli/atlas_resolver.h"
#include "atlas/cli/commit_run.h"
#include "atlas/cli/context.h"
#include "atlas/cli/entry_options.h"
#include "atlas/cli/entry_text.h"
#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "interop/label_file.h"
#include "interop/world_frame.h"

namespace cryoatlas::cli {

namespace fs = std::filesystem;

namespace {

struct ImportOptions {
    std::string atlas, file, source, message, parent;
    std::vector<std::string> names, tags;
    CLI::Option *parentOpt = nullptr, *tagOpt = nullptr;
};

void run(const ImportOptions& o, Context& ctx) {
    ctx.applyThreads();
    std::error_code ec;
    if (!fs::is_regular_file(o.file, ec)) throw NotFoundError(o.file + ": no such label file");
    const std::string file = fs::absolute(o.file).lexically_normal().string();
    store::Atlas atlas = store::Atlas::open(o.atlas);
    const store::SourceRecord source = atlas.source(o.source);
    const std::string hash = hashFile(file);

    const interop::LabelFile labels = interop::readLabelFile(file);
    for (size_t l = 0; l < labels.layers.size(); ++l)
        interop::requireOnSourceGrid(labels, l, o.file, source.dims, source.geometry, o.source);
    if (labels.segments.empty())
        throw InputError(o.file + ": holds no label (every voxel is 0); nothing to import");
    if (!o.names.empty() && o.names.size() != labels.segments.size())
        throw UsageError("--name given " + std::to_string(o.names.size()) + " time(s), but " +
                         o.file + " holds " + std::to_string(labels.segments.size()) +
                         " segment(s); give one name per segment, in order, or none");

    std::vector<std::pair<segment::Recipe, store::CommitRequest>> work;
    for (size_t i = 0; i < labels.segments.size(); ++i) {
        const interop::Segment& s = labels.segments[i];
        segment::Recipe r;
        r.object = "imported from " + fs::path(file).filename().string();
        r.source = {source.name, source.contentHash};
        segment::ClassifyStep c;
        c.kind = segment::ClassifyStep::Kind::Imported;
        c.imported = {file, hash, s.layer, s.label,
                      labels.format == interop::LabelFormat::SegNrrd ? s.name : std::string()};
        r.steps.push_back(std::move(c));
        store::CommitRequest rq;
        rq.entry = o.names.empty() ? s.name : o.names[i];
        rq.message = o.message.empty() ? "imported from " + file : o.message;
        if (o.parentOpt->count()) rq.partOf = o.parent;
        if (o.tagOpt->count()) rq.tags = o.tags;
        store::validateRequest(rq, store::VersionKind::Mask);
        for (const auto& [other, orq] : work)
            if (orq.entry == rq.entry)
                throw InputError(o.file + ": two segments would both become entry '" + rq.entry +
                                 "'; name them with --name");
        work.emplace_back(std::move(r), std::move(rq));
    }

    nlohmann::json doc = {
        {"atlas", o.atlas}, {"file", file}, {"hash", hash}, {"entries", nlohmann::json::array()}};
    std::string text;
    AtlasResolver resolver(atlas);  // shared: the source and the file are read once
    for (auto& [recipe, rq] : work) {
        const CommitOutcome c = commitRecipe(atlas, recipe, rq, resolver);
        nlohmann::json j = store::versionToJson(c.version);
        j.erase("recipe");
        j["seconds"] = c.seconds;
        doc["entries"].push_back(j);
        text += (text.empty() ? "" : "\n") + ("imported " + versionLine(c.version));
    }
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
