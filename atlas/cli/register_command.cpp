// cryoatlas register ATLAS --source MOVING --to FIXED --landmarks FILE --model M
// Fits the moving source's scanner frame to the fixed source's world from landmark pairs, prints
// each landmark's residual and the RMS in mm, and records the transform.
// cryoatlas register ATLAS --source MOVING --to FIXED --segments FILE --name NEW
// The per-zoom-segment registration of a label stack whose camera zoom changed between runs of
// slices: one 2-D similarity per segment, printed with its residuals, and the stack resampled
// onto the fixed grid as a new source NEW (atlas/app/registration.h).
#include <cstdio>

#include "atlas/app/registration.h"
#include "atlas/cli/context.h"
#include "atlas/core/error.h"

namespace cryoatlas::cli {

std::string registrationText(const app::LandmarkRegistration& r) {
    std::string text = "registered " + r.moving + " to " + r.fixed + " (" + r.model + ", " +
                       std::to_string(r.landmarks.pairs.size()) + " landmarks)\n";
    char line[256];
    for (size_t i = 0; i < r.landmarks.pairs.size(); ++i) {
        std::snprintf(line, sizeof line, "  %-20s residual %.4f mm\n",
                      r.landmarks.pairs[i].name.c_str(), r.fit.residualsMm[i]);
        text += line;
    }
    std::snprintf(line, sizeof line, "  RMS %.4f mm", r.fit.rmsMm);
    return text + line;
}

namespace {

struct RegisterOptions {
    std::string atlas, source, to, landmarks, segments, name, model = "affine";
};

std::string segmentsText(const app::SegmentRegistration& r, double mmPerPixel) {
    std::string text = "registered " + r.moving + " to " + r.fixed + " by " +
                       std::to_string(r.fits.size()) + " zoom segment(s)\n";
    char line[256];
    for (size_t i = 0; i < r.fits.size(); ++i) {
        const ingest::SegmentSimilarity& f = r.fits[i];
        std::snprintf(line, sizeof line,
                      "  %-12s slices %lld-%lld  scale %.4f  rotation %.3f deg  shift (%.2f, %.2f) "
                      "px  RMS %.2f px (%.3f mm)\n",
                      f.name.c_str(), static_cast<long long>(f.firstSlice),
                      static_cast<long long>(f.lastSlice), f.scale, f.rotationDeg, f.translation.x,
                      f.translation.y, f.rmsPx, f.rmsPx * mmPerPixel);
        text += line;
        for (size_t k = 0; k < f.residualsPx.size(); ++k) {
            std::snprintf(line, sizeof line, "      %-20s slice %4lld  residual %.2f px\n",
                          r.segments[i].pairs[k].name.c_str(),
                          static_cast<long long>(r.segments[i].pairs[k].slice), f.residualsPx[k]);
            text += line;
        }
    }
    return text + "  -> source " + r.added.name + " (" + formatDims(r.added.dims) +
           ", the grid of " + r.fixed + ")";
}

void run(const RegisterOptions& o, Context& ctx) {
    if (!o.segments.empty()) {
        if (o.name.empty()) throw UsageError("--segments writes a new source: give its --name");
        store::Atlas atlas = store::Atlas::open(o.atlas);
        const app::SegmentRegistration r =
            app::registerBySegments(atlas, o.source, o.to, o.segments, o.name, ctx.execution());
        nlohmann::json doc = app::toJson(r);
        ctx.result(doc, segmentsText(r, atlas.source(o.to).geometry.spacing.x));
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
    const app::LandmarkRegistration r =
        app::registerWithLandmarks(atlas, o.source, o.to, o.landmarks, model);
    nlohmann::json doc = app::toJson(r);
    doc.erase("landmarksRecord");
    ctx.result(doc, registrationText(r));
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
    addCommonOptions(*cmd, ctx, true);
    cmd->callback([o, &ctx] { run(*o, ctx); });
}

}  // namespace cryoatlas::cli
