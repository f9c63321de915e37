// One source volume as the catalog knows it: what it is (modality, voxel type, dims), where it
// sits (geometry, including the current registration), which bytes it is (content hash of the
// voxels, and the blob that holds them), and where it came from (provenance).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "atlas/core/geometry.h"
#include "atlas/core/voxel.h"

namespace cryoatlas::store {

struct RegistrationRecord {
    std::string toSource;           ///< the fixed source's name
    std::string model;              ///< translation-scale, similarity or affine
    glm::dmat4 fixedFromMoving{1};  ///< the landmark fit, fixed world from moving scanner
    double rmsMm = 0.0;
    nlohmann::json landmarks;       ///< the pairs and residuals, as recorded
    std::string createdAt;
};

struct SourceRecord {
    int64_t id = 0;
    std::string name;
    std::string modality;  ///< rgb, ct or mri
    VoxelType voxelType = VoxelType::UInt8;
    Dims dims{0, 0, 0};
    Geometry geometry;     ///< geometry.registration is the current world-from-scanner transform
    std::string contentHash;
    std::string blob;
    nlohmann::json provenance;
    std::string createdAt;
    std::optional<RegistrationRecord> registration;  ///< the newest, if any
};

/// Geometry <-> JSON ({"spacing": [..], "origin": [..], "direction": [[..]..]} row-major).
nlohmann::json geometryToJson(const Geometry& g);
Geometry geometryFromJson(const nlohmann::json& j);
/// 4x4 matrix as 4 rows of 4 numbers.
nlohmann::json matrixToJson(const glm::dmat4& m);
glm::dmat4 matrixFromJson(const nlohmann::json& j);
/// The record as a JSON object (for `info --json`).
nlohmann::json sourceToJson(const SourceRecord& s);

}  // namespace cryoatlas::store
