// cryoatlas register ATLAS --source MOVING --to FIXED --landmarks FILE --model M
// Fits the moving source's scanner frame to the fixed source's world from landmark pairs, prints
// each landmark's residual and the RMS in mm, and records the transform.
#include <cstdio>

#include "atlas/cli/context.h"
#include "atlas/cli/register_run.h"
#include "atlas/core/error.h"
#include "ingest/registration.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

namespace {

struct RegisterOptions {
    std::string atlas, source, to, landmarks, model = "affine";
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

void run(const RegisterOptions& o, Context& ctx) {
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
    cmd->add_option("--landmarks", o->landmarks,
                    "JSON {\"units\": \"voxel\"|\"mm\", \"pairs\": [{\"name\", \"moving\": [x,y,z], "
                    "\"fixed\": [x,y,z]}]}")
        ->required();
    cmd->add_option("--model", o->model, "translation-scale, similarity or affine")
        ->capture_default_str();
    addCommonOptions(*cmd, ctx, false);
    cmd->callback([o, &ctx] { run(*o, ctx); });
}

}  // namespace cryoatlas::cli
