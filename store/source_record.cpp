#include "store/source_record.h"

#include <cmath>

#include "atlas/core/error.h"

namespace cryoatlas::store {

namespace {

glm::dvec3 vec3FromJson(const nlohmann::json& j, const char* what) {
    if (!j.is_array() || j.size() != 3) throw VerificationError(std::string("catalog: bad ") + what);
    glm::dvec3 v;
    for (int i = 0; i < 3; ++i) {
        if (!j[size_t(i)].is_number()) throw VerificationError(std::string("catalog: bad ") + what);
        v[i] = j[size_t(i)].get<double>();
    }
    return v;
}

}  // namespace

nlohmann::json matrixToJson(const glm::dmat4& m) {
    nlohmann::json rows = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m[0][r], m[1][r], m[2][r], m[3][r]});
    return rows;
}

glm::dmat4 matrixFromJson(const nlohmann::json& j) {
    if (!j.is_array() || j.size() != 4) throw VerificationError("catalog: bad 4x4 matrix");
    glm::dmat4 m(1.0);
    for (int r = 0; r < 4; ++r) {
        if (!j[size_t(r)].is_array() || j[size_t(r)].size() != 4)
            throw VerificationError("catalog: bad 4x4 matrix");
        for (int c = 0; c < 4; ++c) m[c][r] = j[size_t(r)][size_t(c)].get<double>();
    }
    return m;
}

nlohmann::json geometryToJson(const Geometry& g) {
    nlohmann::json dir = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) dir.push_back({g.direction[0][r], g.direction[1][r], g.direction[2][r]});
    return {{"spacing", {g.spacing.x, g.spacing.y, g.spacing.z}},
            {"origin", {g.origin.x, g.origin.y, g.origin.z}},
            {"direction", dir}};
}

Geometry geometryFromJson(const nlohmann::json& j) {
    Geometry g;
    g.spacing = vec3FromJson(j.at("spacing"), "spacing");
    g.origin = vec3FromJson(j.at("origin"), "origin");
    const auto& d = j.at("direction");
    if (!d.is_array() || d.size() != 3) throw VerificationError("catalog: bad direction");
    for (int r = 0; r < 3; ++r) {
        const glm::dvec3 row = vec3FromJson(d[size_t(r)], "direction");
        for (int c = 0; c < 3; ++c) g.direction[c][r] = row[c];
    }
    return g;
}

nlohmann::json sourceToJson(const SourceRecord& s) {
    nlohmann::json j = {{"name", s.name},
                        {"modality", s.modality},
                        {"voxelType", std::string(voxelTypeName(s.voxelType))},
                        {"dims", {s.dims[0], s.dims[1], s.dims[2]}},
                        {"geometry", geometryToJson(s.geometry)},
                        {"worldFromVoxel", matrixToJson(s.geometry.worldFromVoxel())},
                        {"contentHash", s.contentHash},
                        {"blob", s.blob},
                        {"provenance", s.provenance},
                        {"createdAt", s.createdAt}};
    if (s.registration)
        j["registration"] = {{"to", s.registration->toSource},
                             {"model", s.registration->model},
                             {"fixedFromMoving", matrixToJson(s.registration->fixedFromMoving)},
                             {"rmsMm", s.registration->rmsMm},
                             {"createdAt", s.registration->createdAt}};
    return j;
}

}  // namespace cryoatlas::store
