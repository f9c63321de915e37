// cryoatlas export ATLAS [NAME[@V]...] --format seg.nrrd|nii|nrrd|stl|obj|gltf --out PATH
//                  [GLOB/--tag/--ontology/--under query flags] [--smoothing N]
// Writes atlas entries in the formats curators use elsewhere. Entries are named (the newest
// version, or NAME@V) and/or chosen by the same query as `ls` (the newest version of each
// match). Label formats put every chosen entry into one file on their common source grid, in the
// atlas world (LPS; interop/world_frame.h): seg.nrrd as 3D Slicer's segmentation (overlapping
// entries in extra layers), nii and nrrd as one label volume (overlaps refused). Mesh formats
// write one closed surface per entry in world mm: PATH is the file for one entry, else a
// directory of NAME.stl / .obj / .gltf. Colours: the atlas records none, so entries take the
// interop palette in the order chosen. Only reads the atlas.
#include <chrono>
#include <cstdio>

#include "atlas/cli/context.h"
#include "atlas/cli/entry_text.h"
#include "atlas/core/error.h"
#include "atlas/core/mask_stats.h"
#include "interop/label_file.h"
#include "interop/mesh.h"
#include "interop/mesh_files.h"
#include "interop/palette.h"
#include "interop/world_frame.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

struct ExportOptions {
    std::string atlas, format, out;
    std::vector<std::string> refs;
    std::string glob, ontology, under;
    std::vector<std::string> tags;
    int smoothing = 1;
};

double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// The chosen versions: named ones first, then the query's, each once.
std::vector<store::VersionRecord> chooseVersions(const store::Atlas& atlas,
                                                 const ExportOptions& o) {
    std::vector<store::VersionRecord> out;
    auto add = [&](const store::VersionRecord& v, bool named) {
        for (const auto& have : out)
            if (have.entry == v.entry) {
                if (have.version != v.version)
                    throw UsageError("entry '" + v.entry + "' is chosen at two versions (" +
                                     have.ref() + " and " + v.ref() + "); export one at a time");
                return;
            }
        if (v.kind != store::VersionKind::Mask) {
            if (!named) return;  // a query's groups are its structure, not masks
            throw InputError(v.ref() + " is a " + store::versionKindName(v.kind) +
                             " and has no mask; choose what is part of it with --under " + v.entry);
        }
        out.push_back(v);
    };
    for (const auto& r : o.refs) add(atlas.version(store::parseVersionRef(r)), true);
    if (!o.glob.empty() || !o.tags.empty() || !o.ontology.empty() || !o.under.empty()) {
        store::EntryQuery q;
        q.nameGlob = o.glob;
        q.tags = o.tags;
        q.ontology = o.ontology;
        q.under = o.under;
        for (const auto& v : atlas.query(q)) add(atlas.version({v.entry, v.version}), false);
    }
    if (out.empty())
        throw InputError(
            "no entry with a mask chosen; name entries (NAME or NAME@V) or query "
            "them (--glob, --tag, --ontology, --under)");
    return out;
}

bool parseFormat(const std::string& name, interop::LabelFormat& label, interop::MeshFormat& mesh) {
    using interop::LabelFormat;
    using interop::MeshFormat;
    if (name == "seg.nrrd") return label = LabelFormat::SegNrrd, true;
    if (name == "nrrd") return label = LabelFormat::Nrrd, true;
    if (name == "nii") return label = LabelFormat::Nifti, true;
    if (name == "stl") return mesh = MeshFormat::Stl, false;
    if (name == "obj") return mesh = MeshFormat::Obj, false;
    if (name == "gltf") return mesh = MeshFormat::Gltf, false;
    throw InputError("--format '" + name +
                     "' is not an export format; valid: seg.nrrd, nii, "
                     "nrrd, stl, obj, gltf");
}

bool isDirectoryPath(const std::string& p) {
    std::error_code ec;
    return fs::is_directory(p, ec) || (!p.empty() && p.back() == '/');
}

void run(const ExportOptions& o, Context& ctx) {
    ctx.applyThreads();
    const auto t0 = Clock::now();
    interop::LabelFormat labelFormat{};
    interop::MeshFormat meshFormat{};
    const bool labels = parseFormat(o.format, labelFormat, meshFormat);
    if (o.out.empty()) throw UsageError("--out PATH is required");
    if (o.smoothing < 0 || o.smoothing > 8)
        throw UsageError("--smoothing " + std::to_string(o.smoothing) + ": valid: 0 to 8 passes");

    const store::Atlas atlas = store::Atlas::open(o.atlas);
    const auto versions = chooseVersions(atlas, o);
    std::vector<Mask> masks;
    masks.reserve(versions.size());
    for (const auto& v : versions) {
        masks.push_back(atlas.loadMask(v));
        masks.back().geometry() =
            interop::worldGeometry(masks.back().geometry(), "entry " + v.ref());
    }
    const double loadSeconds = since(t0);

    nlohmann::json doc = {
        {"atlas", o.atlas}, {"format", o.format}, {"files", nlohmann::json::array()}};
    std::string text;
    char line[512];
    if (labels) {
        const auto t1 = Clock::now();
        std::vector<interop::LabelledMask> in;
        for (size_t i = 0; i < versions.size(); ++i)
            in.push_back({versions[i].entry, &masks[i], interop::paletteColour(i), true});
        const interop::LabelLayers packed =
            interop::packLabels(in, labelFormat != interop::LabelFormat::SegNrrd);
        fs::path path = o.out;
        if (isDirectoryPath(o.out)) {
            fs::create_directories(path);
            path /= (versions.size() == 1 ? versions[0].entry : std::string("entries")) +
                    interop::labelFormatExtension(labelFormat);
        }
        interop::writeLabelFile(packed, labelFormat, path);
        const double seconds = since(t1);
        const auto bytes = int64_t(fs::file_size(path));
        nlohmann::json segs = nlohmann::json::array();
        for (const auto& s : packed.segments)
            segs.push_back({{"name", s.name},
                            {"layer", s.layer},
                            {"label", s.label},
                            {"colour", {s.colour.r, s.colour.g, s.colour.b}}});
        doc["files"].push_back({{"path", path.string()},
                                {"bytes", bytes},
                                {"seconds", seconds},
                                {"layers", packed.layers.size()},
                                {"segments", segs}});
        std::snprintf(line, sizeof line,
                      "wrote %s: %zu entr%s in %zu layer(s), %lld bytes, %.0f ms",
                      path.string().c_str(), versions.size(), versions.size() == 1 ? "y" : "ies",
                      packed.layers.size(), static_cast<long long>(bytes), seconds * 1e3);
        text = line;
    } else {
        const bool single = versions.size() == 1 && !isDirectoryPath(o.out);
        if (!single) fs::create_directories(o.out);
        for (size_t i = 0; i < versions.size(); ++i) {
            const auto t1 = Clock::now();
            const interop::TriangleMesh mesh = interop::meshFromMask(masks[i], {o.smoothing, true});
            const fs::path path =
                single ? fs::path(o.out)
                       : fs::path(o.out) /
                             (versions[i].entry + interop::meshFormatExtension(meshFormat));
            interop::writeMesh(mesh, meshFormat, path, versions[i].entry,
                               interop::paletteColour(i));
            const double seconds = since(t1);
            const interop::MeshCheck check = interop::checkMesh(mesh);
            const double maskMm3 = maskStats(masks[i]).volumeMm3;
            const double error = maskMm3 > 0 ? check.volumeMm3 / maskMm3 - 1.0 : 0.0;
            const auto bytes = int64_t(fs::file_size(path));
            doc["files"].push_back({{"path", path.string()},
                                    {"entry", versions[i].ref()},
                                    {"bytes", bytes},
                                    {"seconds", seconds},
                                    {"triangles", mesh.triangles.size()},
                                    {"vertices", mesh.points.size()},
                                    {"closed", check.closed()},
                                    {"meshMm3", check.volumeMm3},
                                    {"maskMm3", maskMm3},
                                    {"volumeError", error}});
            std::snprintf(
                line, sizeof line,
                "%s%s: %zu triangles, %.1f mm3 (mask %.1f, %+.2f%%)%s, %lld bytes, %.0f ms",
                i ? "\n" : "", path.string().c_str(), mesh.triangles.size(), check.volumeMm3,
                maskMm3, 100.0 * error, check.closed() ? ", closed" : ", NOT closed",
                static_cast<long long>(bytes), seconds * 1e3);
            text += line;
        }
    }
    doc["entries"] = versions.size();
    doc["loadSeconds"] = loadSeconds;
    doc["seconds"] = since(t0);
    ctx.result(doc, text);
}

}  // namespace

void addExportCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<ExportOptions>();
    auto* cmd = app.add_subcommand(
        "export",
        "write entries as a 3D Slicer segmentation, a NIfTI or NRRD label volume, or "
        "STL / OBJ / glTF meshes");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("entries", o->refs, "NAME (the newest version) or NAME@V");
    cmd->add_option("--format", o->format,
                    "seg.nrrd, nii, nrrd (one label file), stl, obj, gltf "
                    "(one mesh per entry)")
        ->required();
    cmd->add_option("--out", o->out,
                    "the file; for meshes of several entries a directory (NAME.stl, ...)")
        ->required();
    cmd->add_option("--glob", o->glob, "also the entries whose names match this shell glob");
    listOption(cmd->add_option("--tag", o->tags, "also the entries with this tag (repeat: all of them)"));
    cmd->add_option("--ontology", o->ontology, "also the entries with this ontology id");
    cmd->add_option("--under", o->under,
                    "also this entry or group and what is (transitively) part of it");
    cmd->add_option("--smoothing", o->smoothing,
                    "meshes: Gaussian passes over the occupancy, whose iso-surface then keeps the "
                    "mask's voxel count inside (default 1; 0: the plain 0.5 crossing, a voxel "
                    "staircase)");
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] { run(*o, ctx); });
}

}  // namespace cryoatlas::cli
