// Registering one source to another, for `register`, the demo and the API:
//   - from landmark pairs: a least-squares transform of the moving source's scanner frame into
//     the fixed source's world (landmarks in voxels go through each source's own frame), recorded
//     as the moving source's registration;
//   - by zoom segments (ingest/zoom_segments.h): one 2-D similarity per run of slices photographed
//     with one camera setting (the LBL frog's masks against its photos), and the moving label
//     stack resampled by them onto the fixed grid as a new source whose provenance records the
//     fits (no single transform of the catalog can express it).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/app/execution.h"
#include "ingest/registration.h"
#include "ingest/zoom_segments.h"
#include "store/atlas.h"

namespace cryoatlas::app {

struct LandmarkRegistration {
    std::string moving, fixed, model, file;
    ingest::LandmarkSet landmarks;       ///< as read
    ingest::RegistrationResult fit;
    store::SourceRecord updated;         ///< the moving source with its new registration
};
/// Transform, residual per landmark, RMS, the moving source's new worldFromVoxel.
nlohmann::json toJson(const LandmarkRegistration& r);

/// Reads the landmarks, fits the model, and records the registration of `moving` to `fixed`.
LandmarkRegistration registerWithLandmarks(store::Atlas& atlas, const std::string& moving,
                                           const std::string& fixed, const std::string& landmarkFile,
                                           ingest::TransformModel model);

struct SegmentRegistration {
    std::string moving, fixed, file;
    std::vector<ingest::ZoomSegment> segments;
    std::vector<ingest::SegmentSimilarity> fits;
    store::SourceRecord added;  ///< the resampled stack, on the fixed grid
};
nlohmann::json toJson(const SegmentRegistration& r);

/// Fits each segment of `segmentsFile` and stores the moving uint8 stack resampled onto the fixed
/// grid as source `name`. UsageError when the moving source is not uint8 or the slice counts
/// differ; ConflictError (field "name") when `name` is taken.
SegmentRegistration registerBySegments(store::Atlas& atlas, const std::string& moving,
                                       const std::string& fixed, const std::string& segmentsFile,
                                       const std::string& name, const Execution& exec);

}  // namespace cryoatlas::app
