#include "atlas/app/import.h"

#include <filesystem>

#include "atlas/app/atlas_resolver.h"
#include "atlas/core/error.h"
#include "atlas/core/hash.h"
#include "interop/label_file.h"

namespace cryoatlas::app {

namespace fs = std::filesystem;

nlohmann::json toJson(const ImportResult& r) {
    nlohmann::json doc = {{"file", r.file}, {"hash", r.hash}, {"entries", nlohmann::json::array()}};
    for (const auto& c : r.entries) doc["entries"].push_back(toJson(c));
    return doc;
}

ImportResult importLabels(store::Atlas& atlas, const ImportRequest& o, const Execution& exec) {
    std::error_code ec;
    if (!fs::is_regular_file(o.file, ec)) throw NotFoundError(o.file + ": no such label file", "file");
    ImportResult out;
    out.file = fs::absolute(o.file).lexically_normal().string();
    const store::SourceRecord source = atlas.source(o.source);
    out.hash = hashFile(out.file);

    const interop::LabelFile labels = interop::readLabelFile(out.file);
    for (size_t l = 0; l < labels.layers.size(); ++l)
        interop::requireOnSourceGrid(labels, l, o.file, source.dims, source.geometry, o.source);
    if (labels.segments.empty())
        throw InputError(o.file + ": holds no label (every voxel is 0); nothing to import", "file");
    if (!o.names.empty() && o.names.size() != labels.segments.size())
        throw UsageError("names given " + std::to_string(o.names.size()) + " time(s), but " +
                             o.file + " holds " + std::to_string(labels.segments.size()) +
                             " segment(s); give one name per segment, in order, or none",
                         "names");

    std::vector<std::pair<segment::Recipe, store::CommitRequest>> work;
    for (size_t i = 0; i < labels.segments.size(); ++i) {
        const interop::Segment& s = labels.segments[i];
        segment::Recipe r;
        r.object = "imported from " + fs::path(out.file).filename().string();
        r.source = {source.name, source.contentHash};
        segment::ClassifyStep c;
        c.kind = segment::ClassifyStep::Kind::Imported;
        c.imported = {out.file, out.hash, s.layer, s.label,
                      labels.format == interop::LabelFormat::SegNrrd ? s.name : std::string()};
        r.steps.push_back(std::move(c));
        store::CommitRequest rq;
        rq.entry = o.names.empty() ? s.name : o.names[i];
        rq.message = o.message.empty() ? "imported from " + out.file : o.message;
        rq.partOf = o.partOf;
        rq.tags = o.tags;
        store::validateRequest(rq, store::VersionKind::Mask);
        for (const auto& [other, orq] : work)
            if (orq.entry == rq.entry)
                throw InputError(o.file + ": two segments would both become entry '" + rq.entry +
                                     "'; name them",
                                 "names");
        work.emplace_back(std::move(r), std::move(rq));
    }
    AtlasResolver resolver(atlas);  // shared: the source and the file are read once
    for (auto& [recipe, rq] : work)
        out.entries.push_back(commitRecipe(atlas, recipe, rq, exec, &resolver));
    return out;
}

}  // namespace cryoatlas::app
