#include "atlas/app/export.h"

#include <filesystem>
#include <map>

#include "atlas/core/error.h"
#include "atlas/core/mask_stats.h"
#include "atlas/core/stopwatch.h"
#include "interop/label_file.h"
#include "interop/mesh.h"
#include "interop/mesh_files.h"
#include "interop/palette.h"
#include "interop/world_frame.h"

namespace cryoatlas::app {

namespace fs = std::filesystem;

namespace {

bool parseFormat(const std::string& name, interop::LabelFormat& label, interop::MeshFormat& mesh) {
    using interop::LabelFormat;
    using interop::MeshFormat;
    if (name == "seg.nrrd") return label = LabelFormat::SegNrrd, true;
    if (name == "nrrd") return label = LabelFormat::Nrrd, true;
    if (name == "nii") return label = LabelFormat::Nifti, true;
    if (name == "stl") return mesh = MeshFormat::Stl, false;
    if (name == "obj") return mesh = MeshFormat::Obj, false;
    if (name == "gltf") return mesh = MeshFormat::Gltf, false;
    throw InputError("format '" + name + "' is not an export format; valid: seg.nrrd, nii, nrrd, "
                     "stl, obj, gltf",
                     "format");
}

bool isDirectoryPath(const std::string& p) {
    std::error_code ec;
    return fs::is_directory(p, ec) || (!p.empty() && p.back() == '/');
}

}  // namespace

bool isLabelFormat(const std::string& format) {
    interop::LabelFormat l{};
    interop::MeshFormat m{};
    return parseFormat(format, l, m);
}

nlohmann::json toJson(const ExportResult& r) {
    nlohmann::json doc = {{"format", r.format}, {"files", nlohmann::json::array()}};
    for (const auto& f : r.files) {
        nlohmann::json j = {{"path", f.path}, {"bytes", f.bytes}, {"seconds", f.seconds}};
        if (!f.entry.empty()) j["entry"] = f.entry;
        j.update(f.details);
        doc["files"].push_back(j);
    }
    doc["entries"] = r.entries;
    doc["loadSeconds"] = r.loadSeconds;
    doc["seconds"] = r.seconds;
    return doc;
}

ExportResult exportEntries(const store::Atlas& atlas, const ExportRequest& rq, const Execution& exec) {
    const Stopwatch t0;
    interop::LabelFormat labelFormat{};
    interop::MeshFormat meshFormat{};
    const bool labels = parseFormat(rq.format, labelFormat, meshFormat);
    if (rq.out.empty()) throw UsageError("an output path is required", "out");
    if (rq.smoothing < 0 || rq.smoothing > 8)
        throw UsageError("smoothing " + std::to_string(rq.smoothing) + ": valid: 0 to 8 passes",
                         "smoothing");

    const auto versions = resolveSelection(atlas, rq.selection, SelectionUse::Masks);
    if (versions.empty())
        throw InputError("no entry with a mask is selected; name entries (NAME or NAME@V) or "
                         "query them (name glob, tags, ontology, under)",
                         "entries");
    // An entry selected at two versions is written twice, each named NAME@V.
    std::map<std::string, int> perEntry;
    for (const auto& v : versions) ++perEntry[v.entry];
    auto nameOf = [&](const store::VersionRecord& v) {
        return perEntry[v.entry] > 1 ? v.entry + "@" + std::to_string(v.version) : v.entry;
    };
    ExportResult out;
    out.format = rq.format;
    out.entries = versions.size();
    return exec.run([&] {
        std::vector<Mask> masks;
        masks.reserve(versions.size());
        for (const auto& v : versions) {
            masks.push_back(atlas.loadMask(v));
            masks.back().geometry() =
                interop::worldGeometry(masks.back().geometry(), "entry " + v.ref());
        }
        out.loadSeconds = t0.seconds();
        exec.checkCancelled();
        if (labels) {
            const Stopwatch t1;
            std::vector<std::string> names;
            std::vector<interop::LabelledMask> in;
            for (size_t i = 0; i < versions.size(); ++i) names.push_back(nameOf(versions[i]));
            for (size_t i = 0; i < versions.size(); ++i)
                in.push_back({names[i], &masks[i], interop::paletteColour(i), true});
            const interop::LabelLayers packed =
                interop::packLabels(in, labelFormat != interop::LabelFormat::SegNrrd);
            fs::path path = rq.out;
            if (isDirectoryPath(rq.out)) {
                fs::create_directories(path);
                path /= (versions.size() == 1 ? versions[0].entry : std::string("entries")) +
                        interop::labelFormatExtension(labelFormat);
            }
            interop::writeLabelFile(packed, labelFormat, path);
            ExportedFile f;
            f.path = path.string();
            f.seconds = t1.seconds();
            f.bytes = int64_t(fs::file_size(path));
            nlohmann::json segs = nlohmann::json::array();
            for (const auto& s : packed.segments)
                segs.push_back({{"name", s.name},
                                {"layer", s.layer},
                                {"label", s.label},
                                {"colour", {s.colour.r, s.colour.g, s.colour.b}}});
            f.details = {{"layers", packed.layers.size()}, {"segments", segs}};
            out.files.push_back(std::move(f));
        } else {
            const bool single = versions.size() == 1 && !isDirectoryPath(rq.out);
            if (!single) fs::create_directories(rq.out);
            for (size_t i = 0; i < versions.size(); ++i) {
                exec.checkCancelled();
                const Stopwatch t1;
                const interop::TriangleMesh mesh = interop::meshFromMask(masks[i], {rq.smoothing, true});
                const fs::path path =
                    single ? fs::path(rq.out)
                           : fs::path(rq.out) / (nameOf(versions[i]) + interop::meshFormatExtension(meshFormat));
                interop::writeMesh(mesh, meshFormat, path, nameOf(versions[i]), interop::paletteColour(i));
                const interop::MeshCheck check = interop::checkMesh(mesh);
                const double maskMm3 = maskStats(masks[i]).volumeMm3;
                ExportedFile f;
                f.path = path.string();
                f.entry = versions[i].ref();
                f.seconds = t1.seconds();
                f.bytes = int64_t(fs::file_size(path));
                f.details = {{"triangles", mesh.triangles.size()},
                             {"vertices", mesh.points.size()},
                             {"closed", check.closed()},
                             {"meshMm3", check.volumeMm3},
                             {"maskMm3", maskMm3},
                             {"volumeError", maskMm3 > 0 ? check.volumeMm3 / maskMm3 - 1.0 : 0.0}};
                out.files.push_back(std::move(f));
            }
        }
        out.seconds = t0.seconds();
        return out;
    });
}

}  // namespace cryoatlas::app
