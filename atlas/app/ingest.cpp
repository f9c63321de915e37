#include "atlas/app/ingest.h"

#include <filesystem>
#include <memory>

#include "atlas/app/source_io.h"
#include "atlas/core/error.h"
#include "atlas/core/log.h"
#include "atlas/core/text.h"
#include "ingest/nrrd.h"
#include "ingest/slice_stack.h"
#include "ingest/vh_raw.h"
#include "ingest/volume_file.h"

namespace cryoatlas::app {

namespace fs = std::filesystem;

namespace {

bool isVhRaw(const std::vector<std::string>& inputs) {
    for (const auto& in : inputs)
        if (text::lower(fs::path(in).extension().string()) != ".raw") return false;
    return !inputs.empty();
}

// A source down-sampled from another: its blob streams through the same route as a file.
store::SourceRecord deriveSource(store::Atlas& atlas, const IngestRequest& o, const Execution& exec) {
    if (!o.inputs.empty())
        throw UsageError("give inputs or a source to down-sample, not both", "inputs");
    if (!o.skip.empty() || o.spacing || o.origin)
        throw UsageError("a source down-sampled from '" + o.fromSource +
                             "' takes its geometry; skip, spacing and origin do not apply",
                         o.skip.empty() ? (o.spacing ? "spacing" : "origin") : "skip");
    if (o.downsample == ingest::BlockSize{1, 1, 1})
        throw UsageError("deriving a source from '" + o.fromSource +
                             "' needs a down-sampling block (its voxels as they are would be the "
                             "same source)",
                         "downsample");
    const store::SourceRecord full = atlas.source(o.fromSource);
    if (!o.modality.empty() && o.modality != full.modality)
        throw UsageError("source '" + full.name + "' is " + full.modality + ", not " + o.modality,
                         "modality");
    const std::string who = "source '" + full.name + "'";
    const auto reader = ingest::openNrrd(atlas.blobs().existingPath(full.blob, who));
    requireCatalogShape(full, reader->type(), reader->dims());
    const nlohmann::json provenance = {
        {"kind", "downsampled-source"},
        {"fullResolution",
         {{"source", full.name},
          {"contentHash", full.contentHash},
          {"block", {o.downsample[0], o.downsample[1], o.downsample[2]}}}}};
    SourceStream stream;
    stream.downsample = o.downsample;
    if (o.slabBytes > 0) stream.slabBytes = o.slabBytes;
    return exec.run([&] {
        return storeSource(atlas, o.name, full.modality, *reader, full.geometry, provenance,
                           stream, exec.progress());
    });
}

}  // namespace

store::SourceRecord ingestSource(store::Atlas& atlas, const IngestRequest& o, const Execution& exec) {
    if (o.spacing && !(o.spacing->x > 0 && o.spacing->y > 0 && o.spacing->z > 0))
        throw UsageError("spacing must be three positive numbers in mm, e.g. 0.33,0.33,1", "spacing");
    if (o.inputs.empty() && o.fromSource.empty())
        throw UsageError("no inputs to ingest: give slices or a volume file, or a source to "
                         "down-sample",
                         "inputs");
    if (o.modality.empty() && o.fromSource.empty())
        throw UsageError("a modality is needed (rgb, ct or mri)", "modality");
    // The name first, so that a taken one fails before minutes of reading.
    if (atlas.hasSource(o.name))
        throw ConflictError("source '" + o.name + "' already exists in atlas " +
                                atlas.dir().string() + "; choose another name",
                            "name");
    if (!o.fromSource.empty()) return deriveSource(atlas, o, exec);
    return exec.run([&] {
        std::unique_ptr<SlabReader> reader;
        ingest::VhRawReader* vhRaw = nullptr;
        nlohmann::json provenance;
        bool fileGeometry = false;
        if (o.inputs.size() == 1 && ingest::isVolumeFile(o.inputs[0])) {
            if (!o.skip.empty())
                throw UsageError("skip applies to slice stacks, not volume files", "skip");
            reader = ingest::openVolumeFile(o.inputs[0]);
            fileGeometry = true;
            provenance = {{"kind", "volume-file"}, {"files", {fs::absolute(o.inputs[0]).string()}}};
        } else {
            const auto files = ingest::listSliceFiles(o.inputs, o.skip);
            nlohmann::json names = nlohmann::json::array();
            for (const auto& f : files) names.push_back(f.filename().string());
            provenance = {{"directory", fs::absolute(files[0]).parent_path().string()},
                          {"files", names}};
            if (isVhRaw(o.inputs)) {
                ingest::VhRawLayout layout;
                layout.width = o.rawWidth;
                layout.height = o.rawHeight;
                auto raw = std::make_unique<ingest::VhRawReader>(files, layout);
                vhRaw = raw.get();
                reader = std::move(raw);
                provenance["kind"] = "vh-raw";
            } else {
                reader = ingest::openSliceStack(files);
                provenance["kind"] = "slice-stack";
                provenance["skipped"] = o.skip;
            }
        }
        exec.checkCancelled();
        Geometry g = reader->geometry();
        if (o.spacing) {
            if (fileGeometry)
                exec.info("the given spacing overrides the spacing recorded in " + o.inputs[0]);
            g.spacing = *o.spacing;
        }
        if (o.origin) g.origin = *o.origin;
        SourceStream stream;
        stream.downsample = o.downsample;
        if (o.slabBytes > 0) stream.slabBytes = o.slabBytes;
        if (o.downsample != ingest::BlockSize{1, 1, 1})
            provenance["downsample"] = {o.downsample[0], o.downsample[1], o.downsample[2]};
        // The missing slices are known once every slice was read, before the row is written.
        const store::SourceRecord s =
            storeSource(atlas, o.name, o.modality, *reader, g, provenance, stream,
                        exec.progress(), [&](nlohmann::json& p) {
                            if (vhRaw) p["missingSlices"] = vhRaw->missingSlices();
                        });
        if (vhRaw) {
            const auto missing = vhRaw->missingSlices();
            if (!missing.empty()) {
                std::string list;
                for (int64_t z : missing) list += (list.empty() ? "" : ", ") + std::to_string(z);
                log::warning(std::to_string(missing.size()) +
                             " all-zero (missing) slice(s) kept as zeros at z = " + list);
            }
        }
        if (!o.spacing && !fileGeometry)
            log::warning("no spacing given for a slice stack; assumed 1,1,1 mm");
        return s;
    });
}

}  // namespace cryoatlas::app
