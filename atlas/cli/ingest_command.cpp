// cryoatlas ingest ATLAS --name NAME --modality rgb|ct|mri [options] PATH...
// Reads a slice stack, a volume file or Visible Human .raw slices, optionally down-samples it,
// and stores it as a new source. Everything is read and checked before the atlas is touched, so
// a failed ingest leaves the atlas as it was.
#include <filesystem>

#include "atlas/cli/context.h"
#include "atlas/cli/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/log.h"
#include "atlas/core/text.h"
#include "ingest/downsample.h"
#include "ingest/slice_stack.h"
#include "ingest/vh_raw.h"
#include "ingest/volume_file.h"

namespace cryoatlas::cli {

namespace fs = std::filesystem;

namespace {

struct IngestOptions {
    std::string atlas, name, modality, spacing, origin, downsample, rawSize = "2048x1216";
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

bool isVhRaw(const std::vector<std::string>& inputs) {
    for (const auto& in : inputs)
        if (text::lower(fs::path(in).extension().string()) != ".raw") return false;
    return !inputs.empty();
}

void run(const IngestOptions& o, Context& ctx) {
    ctx.applyThreads();
    glm::dvec3 spacing{0.0}, origin{0.0};
    try {
        if (!o.spacing.empty()) spacing = text::parseVec3(o.spacing, "--spacing");
        if (!o.origin.empty()) origin = text::parseVec3(o.origin, "--origin");
    } catch (const InputError& e) {
        throw UsageError(e.what());
    }
    if (!o.spacing.empty() && !(spacing.x > 0 && spacing.y > 0 && spacing.z > 0))
        throw UsageError("--spacing must be three positive numbers in mm, e.g. 0.33,0.33,1");
    const ingest::BlockSize block =
        o.downsample.empty() ? ingest::BlockSize{1, 1, 1} : parseBlock(o.downsample);

    // Open the atlas and check the name first, so that these fail before minutes of reading.
    store::Atlas atlas = store::Atlas::open(o.atlas);
    if (atlas.hasSource(o.name))
        throw ConflictError("source '" + o.name + "' already exists in atlas " + o.atlas +
                            "; choose another --name");

    AnyVolume volume;
    nlohmann::json provenance;
    bool fileGeometry = false;
    if (o.inputs.size() == 1 && ingest::isVolumeFile(o.inputs[0])) {
        if (!o.skip.empty()) throw UsageError("--skip applies to slice stacks, not volume files");
        volume = ingest::readVolumeFile(o.inputs[0]);
        fileGeometry = true;
        provenance = {{"kind", "volume-file"}, {"files", {fs::absolute(o.inputs[0]).string()}}};
    } else if (isVhRaw(o.inputs)) {
        const auto size = text::split(o.rawSize, "x,");
        ingest::VhRawLayout layout;
        try {
            if (size.size() != 2) throw InputError("--raw-size");
            layout.width = text::parseInt(size[0], "--raw-size", 1, 1 << 16);
            layout.height = text::parseInt(size[1], "--raw-size", 1, 1 << 16);
        } catch (const InputError&) {
            throw UsageError("--raw-size '" + o.rawSize + "' (valid: WIDTHxHEIGHT, e.g. 2048x1216)");
        }
        const auto files = ingest::listSliceFiles(o.inputs, o.skip);
        auto r = ingest::readVhRawSlices(files, layout, ctx.progress());
        if (!r.missingSlices.empty()) {
            std::string list;
            for (int64_t z : r.missingSlices) list += (list.empty() ? "" : ", ") + std::to_string(z);
            log::warning(std::to_string(r.missingSlices.size()) +
                         " all-zero (missing) slice(s) kept as zeros at z = " + list);
        }
        volume = std::move(r.volume);
        nlohmann::json names = nlohmann::json::array();
        for (const auto& f : files) names.push_back(f.filename().string());
        provenance = {{"kind", "vh-raw"},
                      {"directory", fs::absolute(files[0]).parent_path().string()},
                      {"files", names},
                      {"missingSlices", r.missingSlices}};
    } else {
        const auto files = ingest::listSliceFiles(o.inputs, o.skip);
        volume = ingest::readSliceStack(files, ctx.progress());
        nlohmann::json names = nlohmann::json::array();
        for (const auto& f : files) names.push_back(f.filename().string());
        provenance = {{"kind", "slice-stack"},
                      {"directory", fs::absolute(files[0]).parent_path().string()},
                      {"files", names},
                      {"skipped", o.skip}};
    }

    Geometry& g = geometryOf(volume);
    if (!o.spacing.empty()) {
        if (fileGeometry)
            log::info("--spacing overrides the spacing recorded in " + o.inputs[0]);
        g.spacing = spacing;
    }
    if (!o.origin.empty()) g.origin = origin;
    if (block != ingest::BlockSize{1, 1, 1}) {
        volume = ingest::downsample(volume, block);
        provenance["downsample"] = {block[0], block[1], block[2]};
    }

    const store::SourceRecord s = storeSource(atlas, o.name, o.modality, volume, provenance);
    if (o.spacing.empty() && !fileGeometry)
        log::warning("no --spacing given for a slice stack; assumed 1,1,1 mm");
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
                    "(.nrrd .nhdr .mhd .mha .nii .nii.gz), or Visible Human .raw slices")
        ->required();
    cmd->add_option("--name", o->name, "source name, unique in the atlas")->required();
    cmd->add_option("--modality", o->modality, "rgb, ct or mri")
        ->required()
        ->check(CLI::IsMember({"rgb", "ct", "mri"}));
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
