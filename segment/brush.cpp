#include "segment/brush.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"

namespace cryoatlas::segment {

namespace {

// Far beyond any volume, and small enough that squared mm distances cannot overflow.
constexpr double kMaxCoordinate = 1e15;

// One segment a..b of the stroke (a == b for a lone point), in voxel coordinates, with the
// inclusive voxel range of its bounding box clipped to the volume.
struct Segment {
    glm::dvec3 a{0.0};
    glm::dvec3 abMm{0.0};  // (b - a) * spacing
    double len2 = 0.0;     // |abMm|^2
    Dims lo{0, 0, 0}, hi{-1, -1, -1};
    bool empty() const { return hi[0] < lo[0] || hi[1] < lo[1] || hi[2] < lo[2]; }
};

std::string formatPoint(const glm::dvec3& p) {
    return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ", " + std::to_string(p.z) +
           ")";
}

void validate(const BrushStroke& stroke, const Geometry& geometry) {
    if (stroke.points.empty()) throw InputError("brush stroke: needs at least one point, got none");
    if (!std::isfinite(stroke.radiusMm) || stroke.radiusMm <= 0.0)
        throw InputError("brush stroke: radius must be finite and > 0 mm, got " +
                         std::to_string(stroke.radiusMm));
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(geometry.spacing[a]) || geometry.spacing[a] <= 0.0)
            throw InputError("brush stroke: spacing must be finite and > 0 mm on every axis, got " +
                             std::to_string(geometry.spacing[a]) + " on axis " + "xyz"[a]);
    for (size_t i = 0; i < stroke.points.size(); ++i) {
        const glm::dvec3& p = stroke.points[i];
        for (int a = 0; a < 3; ++a)
            if (!std::isfinite(p[a]) || std::abs(p[a]) > kMaxCoordinate)
                throw InputError("brush stroke: point " + std::to_string(i) + " " + formatPoint(p) +
                                 " is not finite or beyond +-1e15 voxels");
    }
    if (!stroke.planeAxis) return;
    const int axis = *stroke.planeAxis;
    if (axis < 0 || axis > 2)
        throw InputError("brush stroke: planeAxis " + std::to_string(axis) +
                         " is not valid; valid: 0 (x), 1 (y), 2 (z) or none for a 3-D brush");
    const double slice = stroke.points[0][axis];
    for (size_t i = 0; i < stroke.points.size(); ++i) {
        const double c = stroke.points[i][axis];
        if (c != std::round(c) || c != slice)
            throw InputError("brush stroke: a 2-D brush on " + std::string(1, "xyz"[axis]) +
                             " slices needs every point on one integer slice; point " +
                             std::to_string(i) + " " + formatPoint(stroke.points[i]) + " has " +
                             "xyz"[axis] + " = " + std::to_string(c) + ", point 0 has " +
                             std::to_string(slice));
    }
}

Segment makeSegment(const glm::dvec3& a, const glm::dvec3& b, const BrushStroke& stroke,
                    const Dims& dims, const glm::dvec3& spacing) {
    Segment s;
    s.a = a;
    s.abMm = (b - a) * spacing;
    s.len2 = glm::dot(s.abMm, s.abMm);
    for (int k = 0; k < 3; ++k) {
        // One voxel of slack on each side: the exact test per voxel decides, so rounding in the
        // box can never drop a voxel on the boundary.
        const double reach = stroke.radiusMm / spacing[k] + 1.0;
        const double lo = std::ceil(std::min(a[k], b[k]) - reach);
        const double hi = std::floor(std::max(a[k], b[k]) + reach);
        s.lo[k] = int64_t(std::max(lo, 0.0));
        s.hi[k] = int64_t(std::min(hi, double(dims[k] - 1)));
        if (lo > double(dims[k] - 1) || hi < 0.0) s.hi[k] = s.lo[k] - 1;
    }
    if (stroke.planeAxis) {
        const int axis = *stroke.planeAxis;
        const int64_t slice = int64_t(a[axis]);
        s.lo[axis] = slice;
        s.hi[axis] = slice >= 0 && slice < dims[axis] ? slice : slice - 1;
    }
    return s;
}

// Whether voxel centre v lies within r^2 (mm^2) of the segment: the projection onto the segment
// is clamped to its ends.
bool within(const Segment& s, const glm::dvec3& v, const glm::dvec3& spacing, double r2) {
    const glm::dvec3 d = (v - s.a) * spacing;
    double t = 0.0;
    if (s.len2 > 0.0) t = std::clamp(glm::dot(d, s.abMm) / s.len2, 0.0, 1.0);
    const glm::dvec3 e = d - t * s.abMm;
    return glm::dot(e, e) <= r2;
}

// The voxels x0..x1 of row (y, z) worth testing against segment s: the row's chord of the
// infinite cylinder of radius r around the segment's line (of the sphere, for a point), a
// quadratic A u^2 + B u + C <= 0 in u = x - a.x, one voxel wider against rounding and clipped to
// the segment's box. A line within ~6 degrees of x (A small, the chord ill-conditioned) keeps
// the box, which is then thin in y and z anyway. So a long diagonal stroke costs its own volume,
// not its box's. False when the row misses the box.
bool rowRange(const Segment& s, int64_t y, int64_t z, const glm::dvec3& spacing, double r2,
              int64_t& x0, int64_t& x1) {
    if (y < s.lo[1] || y > s.hi[1] || z < s.lo[2] || z > s.hi[2]) return false;
    x0 = s.lo[0];
    x1 = s.hi[0];
    const double sx = spacing.x;
    const glm::dvec3 d(0.0, (double(y) - s.a.y) * spacing.y, (double(z) - s.a.z) * spacing.z);
    double a = sx * sx, b = 0.0, c = glm::dot(d, d) - r2;
    if (s.len2 > 0.0) {
        const double ax = s.abMm.x, dab = glm::dot(d, s.abMm);
        a = sx * sx * (1.0 - ax * ax / s.len2);
        b = -2.0 * sx * ax * dab / s.len2;
        c -= dab * dab / s.len2;
    }
    if (a < 0.01 * sx * sx) return true;
    const double disc = b * b - 4.0 * a * c;
    const double centre = -b / (2.0 * a), half = disc > 0.0 ? std::sqrt(disc) / (2.0 * a) : 0.0;
    const double lo = std::ceil(s.a.x + centre - half - 1.0),
                 hi = std::floor(s.a.x + centre + half + 1.0);
    if (lo > double(x1) || hi < double(x0)) return false;
    x0 = std::max(x0, int64_t(lo));
    x1 = std::min(x1, int64_t(hi));
    return x0 <= x1;
}

}  // namespace

Mask brushMask(const BrushStroke& stroke, const Dims& dims, const Geometry& geometry,
               bool threaded, ZRows rows) {
    validate(stroke, geometry);
    const int64_t zEnd = rowsEnd(rows, dims[2]), zBegin = rows.z0;
    Mask out({dims[0], dims[1], zEnd - zBegin}, subGridGeometry(geometry, {0, 0, zBegin}));
    if (voxelCount(dims) == 0 || out.empty()) return out;
    const glm::dvec3 spacing = geometry.spacing;
    std::vector<Segment> segments;
    const std::vector<glm::dvec3>& p = stroke.points;
    for (size_t i = 0; i < (p.size() == 1 ? 1 : p.size() - 1); ++i) {
        Segment s = makeSegment(p[i], p[p.size() == 1 ? i : i + 1], stroke, dims, spacing);
        if (!s.empty()) segments.push_back(s);
    }
    if (segments.empty()) return out;

    Dims lo = segments[0].lo, hi = segments[0].hi;
    for (const Segment& s : segments)
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], s.lo[k]);
            hi[k] = std::max(hi[k], s.hi[k]);
        }
    lo[2] = std::max(lo[2], zBegin);
    hi[2] = std::min(hi[2], zEnd - 1);
    const double r2 = stroke.radiusMm * stroke.radiusMm;
    // Each z slice is written by one chunk only, and painting is an OR, so neither threads nor
    // the segments' order change the result.
    parallelFor(
        lo[2], hi[2] + 1, 1,
        [&](int64_t z) {
            std::vector<const Segment*> here;
            for (const Segment& s : segments)
                if (z >= s.lo[2] && z <= s.hi[2]) here.push_back(&s);
            for (int64_t y = lo[1]; y <= hi[1]; ++y) {
                uint64_t* row = out.row(y, z - zBegin);
                for (const Segment* s : here) {
                    int64_t x0 = 0, x1 = -1;
                    if (!rowRange(*s, y, z, spacing, r2, x0, x1)) continue;
                    for (int64_t x = x0; x <= x1; ++x)
                        if (within(*s, glm::dvec3(double(x), double(y), double(z)), spacing, r2))
                            row[x >> 6] |= uint64_t(1) << (x & 63);
                }
            }
        },
        threaded);
    return out;
}

}  // namespace cryoatlas::segment
