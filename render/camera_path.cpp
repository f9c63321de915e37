// Arc-length sampling of a polyline: the cumulative lengths of its segments, then for each frame's
// distance s the segment holding it (a forward walk, since the frames' s increase) and the point
// at the fraction of that segment. Segments shorter than 1e-9 of the path carry no direction and
// are skipped, so repeated points are harmless. A frame exactly on an inner vertex looks along
// the segment that starts there (where the camera is going).
#include "render/camera_path.h"

#include <algorithm>
#include <cmath>

#include "atlas/core/error.h"
#include "atlas/core/json_schema.h"
#include "atlas/core/text.h"
#include "schema/json_schemas.h"

namespace cryoatlas::render {

namespace {

bool finite(const glm::dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// u made square to the unit vector t, normalised; zero when u is (nearly) parallel to t.
glm::dvec3 squareTo(const glm::dvec3& u, const glm::dvec3& t) {
    const glm::dvec3 v = u - glm::dot(u, t) * t;
    const double len = glm::length(v);
    return len > 1e-6 ? v / len : glm::dvec3(0.0);
}

}  // namespace

CameraPath cameraPathFromJson(const nlohmann::json& document, const std::string& what) {
    if (document.is_object() && document.contains("points") && document["points"].is_array())
        for (size_t i = 0; i < document["points"].size(); ++i) {
            const auto& p = document["points"][i];
            if (!p.is_array()) continue;
            for (size_t a = 0; a < p.size(); ++a)
                if (p[a].is_number_float() && !std::isfinite(p[a].get<double>()))
                    throw InputError(what + ": points[" + std::to_string(i) + "][" +
                                     std::to_string(a) + "]: is not a finite number");
        }
    validateJson(document, schema::pathSchema(), what);
    CameraPath path;
    for (const auto& p : document["points"])
        path.points.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    path.frames = document["frames"].get<int>();
    if (!(pathLength(path.points) > 0.0))
        throw InputError(what + ": points: every point is the same, " +
                         text::formatNumber(path.points[0].x) + ", " +
                         text::formatNumber(path.points[0].y) + ", " +
                         text::formatNumber(path.points[0].z) +
                         "; a path needs points at least two of which differ");
    return path;
}

double pathLength(const std::vector<glm::dvec3>& points) {
    double total = 0.0;
    for (size_t i = 1; i < points.size(); ++i) total += glm::length(points[i] - points[i - 1]);
    return total;
}

std::vector<PathPose> samplePath(const std::vector<glm::dvec3>& points, int frames,
                                 const glm::dvec3& up) {
    if (points.size() < 2)
        throw InputError("path: " + std::to_string(points.size()) +
                         " point(s); a path needs at least 2 points");
    for (size_t i = 0; i < points.size(); ++i)
        if (!finite(points[i]))
            throw InputError("path: points[" + std::to_string(i) + "] is not finite");
    if (frames < 1)
        throw InputError("path: frames is " + std::to_string(frames) + "; give 1 or more");
    if (!finite(up) || !(glm::length(up) > 0.0))
        throw InputError("path: the camera's up is zero or not finite; give a direction");
    const double total = pathLength(points);
    if (!(total > 0.0) || !std::isfinite(total))
        throw InputError("path: its length is zero (every point is the same); give points at "
                         "least two of which differ");

    // The segments that carry a direction, with their start's arc length.
    struct Segment {
        glm::dvec3 a, dir;
        double s0, len;
    };
    std::vector<Segment> segments;
    double s = 0.0;
    for (size_t i = 1; i < points.size(); ++i) {
        const double len = glm::length(points[i] - points[i - 1]);
        if (len > 1e-9 * total)
            segments.push_back({points[i - 1], (points[i] - points[i - 1]) / len, s, len});
        s += len;
    }

    const glm::dvec3 upHint = glm::normalize(up);
    std::vector<PathPose> poses;
    poses.reserve(size_t(frames));
    size_t k = 0;
    for (int f = 0; f < frames; ++f) {
        const double sf = frames == 1 ? 0.0 : total * double(f) / double(frames - 1);
        // The segment holding sf: the last one that starts at or before it.
        while (k + 1 < segments.size() && segments[k + 1].s0 <= sf) ++k;
        const Segment& g = segments[k];
        PathPose p;
        p.arcMm = sf;
        p.forward = g.dir;
        p.eye = f == frames - 1 && frames > 1 ? points.back()
                                              : g.a + g.dir * std::clamp(sf - g.s0, 0.0, g.len);
        p.up = squareTo(upHint, p.forward);
        if (p.up == glm::dvec3(0.0) && !poses.empty()) {
            // As if the camera had pitched onto the new tangent: the last up, or, where the
            // path turns onto that very up, the way the camera was looking turned back.
            p.up = squareTo(poses.back().up, p.forward);
            if (p.up == glm::dvec3(0.0)) p.up = squareTo(-poses.back().forward, p.forward);
        }
        if (p.up == glm::dvec3(0.0)) {
            // The world axis least aligned with the tangent.
            int axis = 0;
            for (int a = 1; a < 3; ++a)
                if (std::abs(p.forward[a]) < std::abs(p.forward[axis])) axis = a;
            glm::dvec3 e(0.0);
            e[axis] = 1.0;
            p.up = squareTo(e, p.forward);
        }
        poses.push_back(p);
    }
    return poses;
}

CameraSpec cameraAt(const CameraSpec& base, const PathPose& pose) {
    CameraSpec c = base;
    c.view = View::None;
    c.eye = pose.eye;
    c.lookAt = pose.eye + pose.forward;
    c.up = pose.up;
    return c;
}

}  // namespace cryoatlas::render
