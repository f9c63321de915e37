// cryoatlas ingest ATLAS --name NAME --modality rgb|ct|mri [options] PATH...
// Reads a slice stack, a volume file or Visible Human .raw slices, optionally down-samples it,
// and stores it as a new source, streaming it slab by slab; or (--from-source) down-samples an
// existing source into a new one that records it as its full-resolution source. The source's
// row is written only once every slice was read, so a failed ingest leaves the atlas as it was.
#include "atlas/app/ingest.h"
#include "atlas/cli/context.h"
#include "atlas/core/error.h"
#include "atlas/core/text.h"

namespace cryoatlas::cli {

namespace {

struct IngestOptions {
    std::string atlas, name, modality, spacing, origin, downsample, rawSize = "2048x1216",
        fromSource;
    std::vector<std::string> skip, inputs;
};

ingest::BlockSize parseBlock(const std::string& s) {
    try {
        const auto parts = text::split(s, ",x");
        if (parts.size() == 1) {
            const int64_t n = text::parseInt(parts[0], "--downsample", 1, 1024);
            return {n, n, 1};
        }
        if (parts.size() == 3)
            return {text::parseInt(parts[0], "--downsample", 1, 1024),
                    text::parseInt(parts[1], "--downsample", 1, 1024),
                    text::parseInt(parts[2], "--downsample", 1, 1024)};
    } catch (const InputError& e) {
        throw UsageError(e.what());
    }
    throw UsageError("--downsample '" + s + "' (valid: N for N x N in-plane, or NX,NY,NZ)");
}

void run(const IngestOptions& o, Context& ctx) {
    app::IngestRequest rq;
    rq.name = o.name;
    rq.modality = o.modality;
    rq.inputs = o.inputs;
    rq.skip = o.skip;
    rq.fromSource = o.fromSource;
    try {
        if (!o.spacing.empty()) rq.spacing = text::parseVec3(o.spacing, "--spacing");
        if (!o.origin.empty()) rq.origin = text::parseVec3(o.origin, "--origin");
    } catch (const InputError& e) {
        throw UsageError(e.what());
    }
    if (!o.downsample.empty()) rq.downsample = parseBlock(o.downsample);
    const auto size = text::split(o.rawSize, "x,");
    try {
        if (size.size() != 2) throw InputError("--raw-size");
        rq.rawWidth = text::parseInt(size[0], "--raw-size", 1, 1 << 16);
        rq.rawHeight = text::parseInt(size[1], "--raw-size", 1, 1 << 16);
    } catch (const InputError&) {
        throw UsageError("--raw-size '" + o.rawSize + "' (valid: WIDTHxHEIGHT, e.g. 2048x1216)");
    }
    store::Atlas atlas = store::Atlas::open(o.atlas);
    const store::SourceRecord s = app::ingestSource(atlas, rq, ctx.execution());
    const Geometry& sg = s.geometry;
    char line[512];
    std::snprintf(line, sizeof line,
                  "source %s: %s %s, spacing %g x %g x %g mm, content %s, blob %s",
                  s.name.c_str(), formatDims(s.dims).c_str(),
                  std::string(voxelTypeName(s.voxelType)).c_str(), sg.spacing.x, sg.spacing.y,
                  sg.spacing.z, s.contentHash.substr(0, 12).c_str(), s.blob.substr(0, 12).c_str());
    ctx.result(store::sourceToJson(s), line);
}

}  // namespace

void addIngestCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<IngestOptions>();
    auto* cmd = app.add_subcommand("ingest", "store a slice stack or volume file as a source");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("inputs", o->inputs,
                    "a directory of slices, a glob (quote it), slice files, one volume file "
                    "(.nrrd .nhdr .mhd .mha .nii .nii.gz), or Visible Human .raw slices");
    cmd->add_option("--name", o->name, "source name, unique in the atlas")->required();
    cmd->add_option("--modality", o->modality, "rgb, ct or mri (with --from-source: its own)")
        ->check(CLI::IsMember({"rgb", "ct", "mri"}));
    cmd->add_option("--from-source", o->fromSource,
                    "instead of inputs: down-sample this source of the atlas (with --downsample); "
                    "the new source records it as its full-resolution source");
    cmd->add_option("--spacing", o->spacing, "voxel size in mm, X,Y,Z (e.g. 0.33,0.33,1)");
    cmd->add_option("--origin", o->origin, "world mm of the first voxel's centre, X,Y,Z");
    listOption(cmd->add_option("--skip", o->skip,
                               "slice files to leave out, by name or stem (e.g. 15.png); repeat "
                               "or comma-separate"));
    cmd->add_option("--downsample", o->downsample,
                    "block-average: N (N x N in-plane) or NX,NY,NZ");
    cmd->add_option("--raw-size", o->rawSize, "width x height of .raw slices")
        ->capture_default_str();
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] { run(*o, ctx); });
}

}  // namespace cryoatlas::cli
