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
#include <cstdio>

#include "atlas/app/export.h"
#include "atlas/cli/context.h"
#include "atlas/cli/selection_options.h"

namespace cryoatlas::cli {

namespace {

struct ExportOptions {
    std::string atlas, format, out;
    SelectionFlags select;
    int smoothing = 1;
};

std::string exportText(const app::ExportResult& r, bool labels) {
    std::string text;
    char line[512];
    for (size_t i = 0; i < r.files.size(); ++i) {
        const app::ExportedFile& f = r.files[i];
        if (labels) {
            std::snprintf(line, sizeof line, "wrote %s: %zu entr%s in %zu layer(s), %lld bytes, %.0f ms",
                          f.path.c_str(), r.entries, r.entries == 1 ? "y" : "ies",
                          f.details["layers"].get<size_t>(), static_cast<long long>(f.bytes),
                          f.seconds * 1e3);
        } else {
            const double mesh = f.details["meshMm3"], mask = f.details["maskMm3"];
            std::snprintf(line, sizeof line,
                          "%s%s: %zu triangles, %.1f mm3 (mask %.1f, %+.2f%%)%s, %lld bytes, %.0f ms",
                          i ? "\n" : "", f.path.c_str(), f.details["triangles"].get<size_t>(), mesh,
                          mask, 100.0 * f.details["volumeError"].get<double>(),
                          f.details["closed"].get<bool>() ? ", closed" : ", NOT closed",
                          static_cast<long long>(f.bytes), f.seconds * 1e3);
        }
        text += line;
    }
    return text;
}

}  // namespace

void addExportCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<ExportOptions>();
    auto* cmd = app.add_subcommand(
        "export",
        "write entries as a 3D Slicer segmentation, a NIfTI or NRRD label volume, or "
        "STL / OBJ / glTF meshes");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("entries", o->select.entries, "NAME (the newest version) or NAME@V");
    cmd->add_option("--format", o->format,
                    "seg.nrrd, nii, nrrd (one label file), stl, obj, gltf "
                    "(one mesh per entry)")
        ->required();
    cmd->add_option("--out", o->out,
                    "the file; for meshes of several entries a directory (NAME.stl, ...)")
        ->required();
    addQueryOptions(*cmd, o->select, false, "Also the entries of a query");
    cmd->add_option("--smoothing", o->smoothing,
                    "meshes: Gaussian passes over the occupancy, whose iso-surface then keeps the "
                    "mask's voxel count inside (default 1; 0: the plain 0.5 crossing, a voxel "
                    "staircase)");
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] {
        const bool labels = app::isLabelFormat(o->format);
        const store::Atlas atlas = store::Atlas::openForReading(o->atlas);
        const app::ExportResult r = app::exportEntries(
            atlas, {selectionOf(o->select), o->format, o->out, o->smoothing}, ctx.execution());
        nlohmann::json doc = app::toJson(r);
        doc["atlas"] = o->atlas;
        ctx.result(doc, exportText(r, labels));
    });
}

}  // namespace cryoatlas::cli
