// A camera path for a fly-through (virtual endoscopy): a polyline of eye points in world mm
// (schema/path.schema.json, format "cryoatlas-path-1") sampled into camera poses. Frames are
// evenly spaced by arc length, so the camera moves at a constant speed however unevenly the
// points were placed; each frame looks along the segment it lies on (a polyline's tangent), with
// the scene camera's up made square to it (Gram-Schmidt). Where the tangent is parallel to that
// up, the previous frame's up is kept (square to the new tangent), or, where the path turns onto
// that very up, the previous view direction reversed (as a camera pitching up would have it), so
// nothing spins in mid-flight; on the first frame the world axis least aligned with the tangent
// stands in.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "render/scene.h"

namespace cryoatlas::render {

struct CameraPath {
    std::vector<glm::dvec3> points;  ///< mm, at least 2, of non-zero total length
    int frames = 1;                  ///< >= 1
};

/// One frame's camera placement.
struct PathPose {
    glm::dvec3 eye{0.0};      ///< mm
    glm::dvec3 forward{0.0};  ///< unit, along the path
    glm::dvec3 up{0.0};       ///< unit, square to forward
    double arcMm = 0.0;       ///< distance along the path from its first point
};

/// Parses and validates a path document against schema/path.schema.json, then checks its length
/// (NaN and Inf too). Throws InputError "<what>: <path>: <reason>" on the first problem.
CameraPath cameraPathFromJson(const nlohmann::json& document, const std::string& what);

/// The total length of the polyline, mm. Pure.
double pathLength(const std::vector<glm::dvec3>& points);

/// `frames` poses evenly spaced by arc length from the first point to the last (one frame: the
/// first point), up from `up` made square to each tangent. Throws InputError on fewer than 2
/// points, a non-finite point, a path of zero length, frames < 1 or a zero `up`. Pure.
std::vector<PathPose> samplePath(const std::vector<glm::dvec3>& points, int frames,
                                 const glm::dvec3& up);

/// `base` placed at `pose` (eye, look_at one mm ahead, up): everything else (projection, field
/// of view, near plane) is kept. Pure.
CameraSpec cameraAt(const CameraSpec& base, const PathPose& pose);

}  // namespace cryoatlas::render
