#include "segment/structuring_element.h"

#include <cmath>
#include <cstdio>

#include "atlas/core/error.h"

namespace cryoatlas::segment {

namespace {

constexpr double kRadiusTolerance = 1e-9;
// Without a clip, an element larger than this per axis is almost surely a unit mistake (a radius
// in mm read as voxels at 0.01 mm spacing) and would take a very long time to enumerate.
constexpr double kMaxUnclippedExtent = 4096;

struct Resolved {
    ElementShape shape;
    double r;     // radius with tolerance
    double s[3];  // voxel size in the radius unit
};

Resolved resolveParameters(const StructuringElement& e, const glm::dvec3& spacing) {
    if (!std::isfinite(e.radius) || e.radius < 0)
        throw InputError("structuring element radius must be finite and >= 0, got " +
                         std::to_string(e.radius));
    Resolved p{e.shape, e.radius * (1 + kRadiusTolerance), {1, 1, 1}};
    if (e.unit == RadiusUnit::Millimetres) {
        for (int a = 0; a < 3; ++a) {
            if (!std::isfinite(spacing[a]) || spacing[a] <= 0)
                throw InputError(
                    "structuring element with a radius in mm needs a finite, positive "
                    "voxel spacing, got spacing[" +
                    std::to_string(a) + "] = " + std::to_string(spacing[a]));
            p.s[a] = spacing[a];
        }
    }
    return p;
}

// The one membership predicate; runs are derived from it so they can never disagree.
bool inside(const Resolved& p, int64_t dx, int64_t dy, int64_t dz) {
    const double x = std::abs(double(dx)) * p.s[0];
    const double y = std::abs(double(dy)) * p.s[1];
    const double z = std::abs(double(dz)) * p.s[2];
    switch (p.shape) {
        case ElementShape::Face6:
            return x + y + z <= p.r;
        case ElementShape::FaceEdge18:
            return x <= p.r && y <= p.r && z <= p.r && x + y + z <= 2 * p.r;
        case ElementShape::Full26:
            return x <= p.r && y <= p.r && z <= p.r;
        case ElementShape::Ball:
            return x * x + y * y + z * z <= p.r * p.r;
    }
    return false;
}

}  // namespace

int64_t ElementRuns::voxelCount() const {
    int64_t n = 0;
    for (const ElementRun& r : runs) n += 2 * r.halfWidth + 1;
    return n;
}

std::string elementShapeName(ElementShape shape) {
    switch (shape) {
        case ElementShape::Face6:
            return "face6";
        case ElementShape::FaceEdge18:
            return "faceedge18";
        case ElementShape::Full26:
            return "full26";
        case ElementShape::Ball:
            return "ball";
    }
    return "unknown";
}

ElementShape elementShapeFromName(const std::string& name) {
    for (ElementShape s :
         {ElementShape::Face6, ElementShape::FaceEdge18, ElementShape::Full26, ElementShape::Ball})
        if (name == elementShapeName(s)) return s;
    throw InputError("structuring element '" + name +
                     "' is unknown; valid: face6, faceedge18, full26, ball");
}

std::string describe(const StructuringElement& e) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s r=%g %s", elementShapeName(e.shape).c_str(), e.radius,
                  e.unit == RadiusUnit::Voxels ? "vox" : "mm");
    return buf;
}

bool elementContains(const StructuringElement& element, const glm::dvec3& spacing, int64_t dx,
                     int64_t dy, int64_t dz) {
    return inside(resolveParameters(element, spacing), dx, dy, dz);
}

ElementRuns resolveElement(const StructuringElement& element, const glm::dvec3& spacing,
                           const int64_t clip[3]) {
    const Resolved p = resolveParameters(element, spacing);
    ElementRuns out;
    for (int a = 0; a < 3; ++a) {
        double e = std::floor(p.r / p.s[a]);
        if (clip && clip[a] >= 0)
            e = std::min(e, double(clip[a]));
        else if (e > kMaxUnclippedExtent)
            throw InputError("structuring element " + describe(element) + " spans more than " +
                             std::to_string(int64_t(kMaxUnclippedExtent)) +
                             " voxels along an axis; use a smaller radius");
        out.extent[a] = int64_t(e);
        // Rounding in floor(r / s) may be off by one; settle it with the predicate itself.
        int64_t d[3] = {0, 0, 0};
        auto test = [&](int64_t k) {
            d[a] = k;
            return inside(p, d[0], d[1], d[2]);
        };
        if (!(clip && clip[a] >= 0 && out.extent[a] >= clip[a]))
            while (test(out.extent[a] + 1)) ++out.extent[a];
        while (out.extent[a] > 0 && !test(out.extent[a])) --out.extent[a];
    }
    const int64_t ex = out.extent[0], ey = out.extent[1], ez = out.extent[2];
    for (int64_t dz = -ez; dz <= ez; ++dz)
        for (int64_t dy = -ey; dy <= ey; ++dy) {
            if (!inside(p, 0, dy, dz)) continue;
            // Estimate the half width from the shape's closed form, then settle it exactly.
            const double y = std::abs(double(dy)) * p.s[1], z = std::abs(double(dz)) * p.s[2];
            double est = 0;
            switch (p.shape) {
                case ElementShape::Face6:
                    est = (p.r - y - z) / p.s[0];
                    break;
                case ElementShape::FaceEdge18:
                    est = std::min(p.r, 2 * p.r - y - z) / p.s[0];
                    break;
                case ElementShape::Full26:
                    est = p.r / p.s[0];
                    break;
                case ElementShape::Ball:
                    est = std::sqrt(std::max(0.0, p.r * p.r - y * y - z * z)) / p.s[0];
                    break;
            }
            int64_t h = int64_t(std::min(std::max(0.0, std::floor(est)), double(ex)));
            while (h < ex && inside(p, h + 1, dy, dz)) ++h;
            while (h > 0 && !inside(p, h, dy, dz)) --h;
            out.runs.push_back({dy, dz, h});
        }
    return out;
}

}  // namespace cryoatlas::segment
