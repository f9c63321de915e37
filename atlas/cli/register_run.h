// Registering one source to another from a landmark file, shared by `register` and `demo`.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "ingest/registration.h"
#include "store/atlas.h"

namespace cryoatlas::cli {

struct RegisterOutcome {
    nlohmann::json summary;  ///< transform, residual per landmark, RMS
    std::string text;        ///< the same as a human-readable table
    double rmsMm = 0.0;
};

/// Reads the landmarks (voxel units go through each source's own frame), fits the model, and
/// records the registration of `moving` to `fixed` in the atlas.
RegisterOutcome registerWithLandmarks(store::Atlas& atlas, const std::string& moving,
                                      const std::string& fixed, const std::string& landmarkFile,
                                      ingest::TransformModel model);

}  // namespace cryoatlas::cli
