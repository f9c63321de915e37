// cryoatlas register ATLAS --source MOVING --to FIXED --landmarks FILE --model M
// Fits the moving source's scanner frame to the fixed source's world from landmark pairs, prints
// each landmark's residual and the RMS in mm, and records the transform.
// cryoatlas register ATLAS --source MOVING --to FIXED --segments FILE --name NEW
// The per-zoom-segment registration (ingest/zoom_segments.h) of a label stack whose camera zoom
// changed between runs of slices (the LBL frog's masks against its photos): one 2-D similarity
// per segment, printed with its residuals, and the moving stack resampled by them (nearest
// neighbour) onto the fixed source's grid as a new source NEW, whose provenance records the fits.
// No single transform of the catalog can express it, so the result is a source of its own.
#include <cstdio>

#include "atlas/cli/context.h"
#include "atlas/cli/register_run.h"
#include "atlas/cli/source_io.h"
#include "atlas/core/error.h"
#include "ingest/registration.h"
#include "ingest/zoom_segments.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

namespace {

struct RegisterOptions {
    std::string atlas, source, to, landmarks, segments, name, model = "affine";
};

glm::dvec3 apply(const glm::dmat4& m, const glm::dvec3& p) {
    return glm::dvec3(m * glm::dvec4(p, 1.0));
}

}  // namespace

RegisterOutcome registerWithLandmarks(store::Atlas& atlas, const std::string& movingName,
                                      const std::string& fixedName,
                                      const std::string& landmarkFile,
                                      ingest::TransformModel model) {
    const store::SourceRecord moving = atlas.source(movingName), fixed = atlas.source(fixedName);
    const ingest::LandmarkSet set = ingest::readLandmarkFile(landmarkFile);
    const std::string modelName(ingest::transformModelName(model));

    // Landmarks in voxels are taken to millimetres through each source's own frame: the moving
    // one's scanner frame (its registration is what we fit) and the fixed one's world.
    std::vector<ingest::LandmarkPair> mm = set.pairs;
    if (set.units == ingest::LandmarkUnits::Voxel) {
        const glm::dmat4 movingMm = moving.geometry.scannerFromVoxel();
        const glm::dmat4 fixedMm = fixed.geometry.worldFromVoxel();
        for (auto& p : mm) {
            p.moving = apply(movingMm, p.moving);
            p.fixed = apply(fixedMm, p.fixed);
        }
    } else {
        // Fixed points in mm are in the fixed source's scanner frame; take them to its world.
        for (auto& p : mm) p.fixed = apply(fixed.geometry.registration, p.fixed);
    }
    const ingest::RegistrationResult r = ingest::fitLandmarks(mm, model);

    nlohmann::json pairs = nlohmann::json::array();
    std::string text = "registered " + moving.name + " to " + fixed.name + " (" + modelName + ", " +
                       std::to_string(mm.size()) + " landmarks)\n";
    for (size_t i = 0; i < mm.size(); ++i) {
        pairs.push_back({{"name", set.pairs[i].name},
                         {"moving", {set.pairs[i].moving.x, set.pairs[i].moving.y, set.pairs[i].moving.z}},
                         {"fixed", {set.pairs[i].fixed.x, set.pairs[i].fixed.y, set.pairs[i].fixed.z}},
                         {"residualMm", r.residualsMm[i]}});
        char line[256];
        std::snprintf(line, sizeof line, "  %-20s residual %.4f mm\n", set.pairs[i].name.c_str(),
                      r.residualsMm[i]);
        text += line;
    }
    char rms[96];
    std::snprintf(rms, sizeof rms, "  RMS %.4f mm", r.rmsMm);
    text += rms;
    const nlohmann::json landmarks = {{"units", set.units == ingest::LandmarkUnits::Voxel ? "voxel" : "mm"},
                                      {"file", landmarkFile},
                                      {"pairs", pairs}};
    const store::SourceRecord updated = atlas.addRegistration(
        moving.name, fixed.name, modelName, r.fixedFromMoving, r.rmsMm, landmarks);
    RegisterOutcome out;
    out.summary = {{"source", moving.name},
                   {"to", fixed.name},
                   {"model", modelName},
                   {"rmsMm", r.rmsMm},
                   {"fixedFromMoving", store::matrixToJson(r.fixedFromMoving)},
                   {"worldFromVoxel", store::matrixToJson(updated.geometry.worldFromVoxel())},
                   {"landmarks", pairs}};
    out.text = text;
    out.rmsMm = r.rmsMm;
    return out;
}

namespace {

void runSegments(const RegisterOptions& o, Context& ctx) {
    store::Atlas atlas = store::Atlas::open(o.atlas);
    const store::SourceRecord moving = atlas.source(o.source), fixed = atlas.source(o.to);
    if (moving.voxelType != VoxelType::UInt8)
        throw UsageError("--segments resamples a uint8 label stack, but source '" + moving.name +
                         "' is " + std::string(voxelTypeName(moving.voxelType)));
    if (moving.dims[2] != fixed.dims[2])
        throw UsageError("--segments maps slice k of '" + moving.name + "' to slice k of '" +
                         fixed.name + "', but they have " + std::to_string(moving.dims[2]) + " and " +
                         std::to_string(fixed.dims[2]) + " slices; ingest them so they correspond");
    const std::vector<ingest::ZoomSegment> segments = ingest::readZoomSegmentFile(o.segments);
    std::vector<ingest::SegmentSimilarity> fits;
    for (const ingest::ZoomSegment& s : segments) fits.push_back(ingest::fitZoomSegment(s));

    const double mmPerPixel = fixed.geometry.spacing.x;
    std::string text = "registered " + moving.name + " to " + fixed.name + " by " +
                       std::to_string(fits.size()) + " zoom segment(s)\n";
    nlohmann::json jFits = nlohmann::json::array();
    for (size_t i = 0; i < fits.size(); ++i) {
        const ingest::SegmentSimilarity& f = fits[i];
        char line[256];
        std::snprintf(line, sizeof line,
                      "  %-12s slices %lld-%lld  scale %.4f  rotation %.3f deg  shift (%.2f, %.2f) "
                      "px  RMS %.2f px (%.3f mm)\n",
                      f.name.c_str(), static_cast<long long>(f.firstSlice),
                      static_cast<long long>(f.lastSlice), f.scale, f.rotationDeg, f.translation.x,
                      f.translation.y, f.rmsPx, f.rmsPx * mmPerPixel);
        text += line;
        nlohmann::json residuals = nlohmann::json::array();
        for (size_t k = 0; k < f.residualsPx.size(); ++k) {
            std::snprintf(line, sizeof line, "      %-20s slice %4lld  residual %.2f px\n",
                          segments[i].pairs[k].name.c_str(),
                          static_cast<long long>(segments[i].pairs[k].slice), f.residualsPx[k]);
            text += line;
            residuals.push_back({{"name", segments[i].pairs[k].name}, {"residualPx", f.residualsPx[k]}});
        }
        nlohmann::json m = nlohmann::json::array();
        for (int r = 0; r < 3; ++r) m.push_back({f.fixedFromMoving[0][r], f.fixedFromMoving[1][r], f.fixedFromMoving[2][r]});
        jFits.push_back({{"name", f.name},
                         {"slices", {f.firstSlice, f.lastSlice}},
                         {"scale", f.scale},
                         {"rotationDeg", f.rotationDeg},
                         {"translationPx", {f.translation.x, f.translation.y}},
                         {"fixedFromMoving", m},
                         {"rmsPx", f.rmsPx},
                         {"pairs", residuals}});
    }
    const AnyVolume labels = loadSource(atlas, moving);
    AnyVolume resampled = ingest::resampleZoomSegments(std::get<Volume<uint8_t>>(labels), fits,
                                                       fixed.dims, fixed.geometry);
    const nlohmann::json provenance = {{"registeredFrom", moving.name},
                                       {"to", fixed.name},
                                       {"segmentsFile", o.segments},
                                       {"segments", jFits}};
    const store::SourceRecord added =
        storeSource(atlas, o.name, moving.modality, resampled, provenance);
    text += "  -> source " + added.name + " (" + formatDims(added.dims) + ", the grid of " +
            fixed.name + ")";
    ctx.result({{"source", moving.name}, {"to", fixed.name}, {"name", added.name},
                {"contentHash", added.contentHash}, {"segments", jFits}},
               text);
}

void run(const RegisterOptions& o, Context& ctx) {
    if (!o.segments.empty()) {
        if (o.name.empty()) throw UsageError("--segments writes a new source: give its --name");
        runSegments(o, ctx);
        return;
    }
    if (o.landmarks.empty()) throw UsageError("give --landmarks FILE (or --segments FILE --name NEW)");
    if (!o.name.empty()) throw UsageError("--name goes with --segments");
    const ingest::TransformModel model = [&] {
        try {
            return ingest::parseTransformModel(o.model);
        } catch (const InputError& e) {
            throw UsageError(std::string("--model: ") + e.what());
        }
    }();
    store::Atlas atlas = store::Atlas::open(o.atlas);
    const RegisterOutcome r = registerWithLandmarks(atlas, o.source, o.to, o.landmarks, model);
    ctx.result(r.summary, r.text);
}

}  // namespace

void addRegisterCommand(CLI::App& app, Context& ctx) {
    auto o = std::make_shared<RegisterOptions>();
    auto* cmd = app.add_subcommand("register", "fit a source to another from landmark pairs");
    cmd->add_option("atlas", o->atlas, "atlas directory")->required();
    cmd->add_option("--source", o->source, "the moving source")->required();
    cmd->add_option("--to", o->to, "the fixed source")->required();
    auto* landmarks = cmd->add_option(
        "--landmarks", o->landmarks,
        "JSON {\"units\": \"voxel\"|\"mm\", \"pairs\": [{\"name\", \"moving\": [x,y,z], "
        "\"fixed\": [x,y,z]}]}");
    cmd->add_option("--segments", o->segments,
                    "per-zoom-segment 2-D similarities instead: JSON {\"units\": \"pixel\", "
                    "\"segments\": [{\"name\", \"slices\": [first, last], \"pairs\": [{\"name\", "
                    "\"slice\", \"moving\": [x,y], \"fixed\": [x,y]}]}]}")
        ->excludes(landmarks);
    cmd->add_option("--name", o->name, "with --segments: the new source on the fixed grid");
    cmd->add_option("--model", o->model, "translation-scale, similarity or affine")
        ->capture_default_str();
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] { run(*o, ctx); });
}

}  // namespace cryoatlas::cli
