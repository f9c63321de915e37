#include "atlas/app/registration.h"

#include "atlas/app/source_io.h"
#include "atlas/core/error.h"

namespace cryoatlas::app {

namespace {

glm::dvec3 apply(const glm::dmat4& m, const glm::dvec3& p) {
    return glm::dvec3(m * glm::dvec4(p, 1.0));
}

nlohmann::json vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

}  // namespace

LandmarkRegistration registerWithLandmarks(store::Atlas& atlas, const std::string& movingName,
                                           const std::string& fixedName,
                                           const std::string& landmarkFile,
                                           ingest::TransformModel model) {
    const store::SourceRecord moving = atlas.source(movingName), fixed = atlas.source(fixedName);
    LandmarkRegistration out;
    out.moving = moving.name;
    out.fixed = fixed.name;
    out.model = std::string(ingest::transformModelName(model));
    out.file = landmarkFile;
    out.landmarks = ingest::readLandmarkFile(landmarkFile);

    // Landmarks in voxels are taken to millimetres through each source's own frame: the moving
    // one's scanner frame (its registration is what we fit) and the fixed one's world.
    std::vector<ingest::LandmarkPair> mm = out.landmarks.pairs;
    if (out.landmarks.units == ingest::LandmarkUnits::Voxel) {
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
    out.fit = ingest::fitLandmarks(mm, model);
    out.updated = atlas.addRegistration(moving.name, fixed.name, out.model, out.fit.fixedFromMoving,
                                        out.fit.rmsMm, toJson(out)["landmarksRecord"]);
    return out;
}

nlohmann::json toJson(const LandmarkRegistration& r) {
    nlohmann::json pairs = nlohmann::json::array();
    for (size_t i = 0; i < r.landmarks.pairs.size(); ++i) {
        const auto& p = r.landmarks.pairs[i];
        pairs.push_back({{"name", p.name},
                         {"moving", vec(p.moving)},
                         {"fixed", vec(p.fixed)},
                         {"residualMm", i < r.fit.residualsMm.size() ? r.fit.residualsMm[i] : 0.0}});
    }
    const nlohmann::json record = {
        {"units", r.landmarks.units == ingest::LandmarkUnits::Voxel ? "voxel" : "mm"},
        {"file", r.file},
        {"pairs", pairs}};
    return {{"source", r.moving},
            {"to", r.fixed},
            {"model", r.model},
            {"rmsMm", r.fit.rmsMm},
            {"fixedFromMoving", store::matrixToJson(r.fit.fixedFromMoving)},
            {"worldFromVoxel", store::matrixToJson(r.updated.geometry.worldFromVoxel())},
            {"landmarks", pairs},
            {"landmarksRecord", record}};
}

SegmentRegistration registerBySegments(store::Atlas& atlas, const std::string& movingName,
                                       const std::string& fixedName, const std::string& file,
                                       const std::string& name, const Execution& exec) {
    const store::SourceRecord moving = atlas.source(movingName), fixed = atlas.source(fixedName);
    if (moving.voxelType != VoxelType::UInt8)
        throw UsageError("registration by segments resamples a uint8 label stack, but source '" +
                         moving.name + "' is " + std::string(voxelTypeName(moving.voxelType)));
    if (moving.dims[2] != fixed.dims[2])
        throw UsageError("registration by segments maps slice k of '" + moving.name +
                         "' to slice k of '" + fixed.name + "', but they have " +
                         std::to_string(moving.dims[2]) + " and " + std::to_string(fixed.dims[2]) +
                         " slices; ingest them so they correspond");
    SegmentRegistration out;
    out.moving = moving.name;
    out.fixed = fixed.name;
    out.file = file;
    out.segments = ingest::readZoomSegmentFile(file);
    for (const ingest::ZoomSegment& s : out.segments) out.fits.push_back(ingest::fitZoomSegment(s));
    const AnyVolume labels = loadSource(atlas, moving);
    AnyVolume resampled = exec.run([&] {
        return AnyVolume(ingest::resampleZoomSegments(std::get<Volume<uint8_t>>(labels), out.fits,
                                                      fixed.dims, fixed.geometry));
    });
    nlohmann::json provenance = toJson(out);
    provenance = {{"registeredFrom", moving.name},
                  {"to", fixed.name},
                  {"segmentsFile", file},
                  {"segments", provenance["segments"]}};
    out.added = storeSource(atlas, name, moving.modality, resampled, provenance);
    return out;
}

nlohmann::json toJson(const SegmentRegistration& r) {
    nlohmann::json fits = nlohmann::json::array();
    for (size_t i = 0; i < r.fits.size(); ++i) {
        const ingest::SegmentSimilarity& f = r.fits[i];
        nlohmann::json residuals = nlohmann::json::array();
        for (size_t k = 0; k < f.residualsPx.size(); ++k)
            residuals.push_back({{"name", r.segments[i].pairs[k].name},
                                 {"slice", r.segments[i].pairs[k].slice},
                                 {"residualPx", f.residualsPx[k]}});
        nlohmann::json m = nlohmann::json::array();
        for (int row = 0; row < 3; ++row)
            m.push_back({f.fixedFromMoving[0][row], f.fixedFromMoving[1][row], f.fixedFromMoving[2][row]});
        fits.push_back({{"name", f.name},
                        {"slices", {f.firstSlice, f.lastSlice}},
                        {"scale", f.scale},
                        {"rotationDeg", f.rotationDeg},
                        {"translationPx", {f.translation.x, f.translation.y}},
                        {"fixedFromMoving", m},
                        {"rmsPx", f.rmsPx},
                        {"pairs", residuals}});
    }
    nlohmann::json doc = {{"source", r.moving}, {"to", r.fixed}, {"segments", fits}};
    if (!r.added.name.empty()) {
        doc["name"] = r.added.name;
        doc["contentHash"] = r.added.contentHash;
    }
    return doc;
}

}  // namespace cryoatlas::app
