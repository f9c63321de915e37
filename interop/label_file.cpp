#include "interop/label_file.h"

#include "atlas/core/error.h"
#include "atlas/core/text.h"
#include "ingest/metaimage.h"
#include "ingest/nifti.h"
#include "ingest/nrrd.h"
#include "interop/nifti_writer.h"
#include "interop/slicer_segmentation.h"
#include "interop/world_frame.h"

namespace cryoatlas::interop {

namespace fs = std::filesystem;

namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() &&
           s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// A geometry given in RAS, in LPS, or back (the same mapping both ways).
Geometry flipRasLps(const Geometry& g) {
    const glm::dmat4 m = rasFromLps() * g.worldFromVoxel();
    Geometry out;
    for (int c = 0; c < 3; ++c) {
        out.spacing[c] = glm::length(glm::dvec3(m[c]));
        out.direction[c] = glm::dvec3(m[c]) / out.spacing[c];
    }
    out.origin = glm::dvec3(m[3]);
    return out;
}

void flipRasLps(AnyVolume& v) { geometryOf(v) = flipRasLps(geometryOf(v)); }

std::vector<Segment> segmentsOfValues(const std::vector<AnyVolume>& layers,
                                      const std::string& what) {
    std::vector<Segment> out;
    for (size_t l = 0; l < layers.size(); ++l)
        for (int64_t v : labelValues(layers[l], what)) {
            Segment s;
            s.name = "label_" + std::to_string(v);
            s.layer = int(l);
            s.label = v;
            out.push_back(s);
        }
    return out;
}

}  // namespace

const char* labelFormatName(LabelFormat format) {
    switch (format) {
        case LabelFormat::SegNrrd:
            return "seg.nrrd";
        case LabelFormat::Nrrd:
            return "nrrd";
        case LabelFormat::Nifti:
            return "nii";
        case LabelFormat::MetaImage:
            return "mhd";
    }
    return "nrrd";
}

const char* labelFormatExtension(LabelFormat format) {
    switch (format) {
        case LabelFormat::SegNrrd:
            return ".seg.nrrd";
        case LabelFormat::Nrrd:
            return ".nrrd";
        case LabelFormat::Nifti:
            return ".nii";
        case LabelFormat::MetaImage:
            return ".mhd";
    }
    return ".nrrd";
}

void writeLabelFile(const LabelLayers& labels, LabelFormat format, const fs::path& path) {
    if (format == LabelFormat::MetaImage)
        throw UsageError(path.string() + ": MetaImage label files are read only; write seg.nrrd, "
                                         "nrrd or nii");
    if (labels.layers.empty()) throw UsageError(path.string() + ": no entries to write");
    if (format != LabelFormat::SegNrrd && labels.layers.size() != 1)
        throw UsageError(path.string() + ": a " + labelFormatName(format) +
                         " label volume holds one layer, not " +
                         std::to_string(labels.layers.size()));
    switch (format) {
        case LabelFormat::SegNrrd: {
            ingest::NrrdExtras extras;
            extras.space = "left-posterior-superior";
            extras.keyValues = segmentationHeader(labels.segments);
            ingest::writeNrrdLayers(labels.layers, path, extras, ingest::NrrdEncoding::Gzip);
            return;
        }
        case LabelFormat::Nrrd: {
            ingest::NrrdExtras extras;
            extras.space = "left-posterior-superior";
            ingest::writeNrrdLayers(labels.layers, path, extras, ingest::NrrdEncoding::Gzip);
            return;
        }
        case LabelFormat::Nifti:
            writeNiftiLabels(labels.layers.front(), path);
            return;
        case LabelFormat::MetaImage:
            break;  // refused above
    }
}

void requireOnSourceGrid(const LabelFile& file, size_t layer, const std::string& fileName,
                         const Dims& sourceDims, const Geometry& source,
                         const std::string& sourceName) {
    const AnyVolume& v = file.layers.at(layer);
    if (dimsOf(v) == sourceDims) {
        const Geometry stored = file.fromRas ? flipRasLps(geometryOf(v)) : geometryOf(v);
        Geometry scanner = source;
        scanner.registration = glm::dmat4(1.0);
        if (gridDistanceMm(stored, scanner, sourceDims) <= gridToleranceMm(scanner, sourceDims))
            return;
    }
    requireSameGrid(dimsOf(v), geometryOf(v), fileName, sourceDims, source, sourceName);
}

LabelFile readLabelFile(const fs::path& path) {
    const std::string file = path.string();
    const std::string name = text::lower(path.filename().string());
    LabelFile out;
    if (endsWith(name, ".nii") || endsWith(name, ".nii.gz")) {
        out.format = LabelFormat::Nifti;
        out.layers.push_back(ingest::readNifti(path));
        flipRasLps(out.layers.back());
        out.fromRas = true;
        out.segments = segmentsOfValues(out.layers, file);
        return out;
    }
    if (endsWith(name, ".mhd") || endsWith(name, ".mha")) {  // ITK's frame is LPS, as ours
        out.format = LabelFormat::MetaImage;
        out.layers.push_back(ingest::readMetaImage(path));
        out.segments = segmentsOfValues(out.layers, file);
        return out;
    }
    if (!endsWith(name, ".nrrd") && !endsWith(name, ".nhdr"))
        throw InputError(file +
                         ": not a label file; valid: .seg.nrrd, .nrrd, .nhdr, .nii, "
                         ".nii.gz, .mhd, .mha");
    ingest::NrrdLayers n = ingest::readNrrdLayers(path);
    out.layers = std::move(n.layers);
    const std::string space = text::lower(text::trim(n.space));
    if (space == "right-anterior-superior" || space == "ras") {
        for (AnyVolume& v : out.layers) flipRasLps(v);
        out.fromRas = true;
    } else if (!space.empty() && space != "left-posterior-superior" && space != "lps") {
        throw InputError(file + ": NRRD space '" + n.space +
                         "' is not anatomical; valid: left-posterior-superior, "
                         "right-anterior-superior");
    }
    if (isSegmentationHeader(n.keyValues)) {
        out.format = LabelFormat::SegNrrd;
        out.segments = segmentsFromHeader(n.keyValues, int(out.layers.size()), file);
        if (out.segments.empty())
            throw InputError(file +
                             ": the segmentation header's Segment keys define no segment; "
                             "each needs SegmentN_LabelValue (N a number)");
    } else {
        out.format = LabelFormat::Nrrd;
        out.segments = segmentsOfValues(out.layers, file);
    }
    return out;
}

}  // namespace cryoatlas::interop
