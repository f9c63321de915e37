#include "segment/slice_edit.h"

#include <algorithm>
#include <cmath>

#include "atlas/core/error.h"

namespace cryoatlas::segment {

namespace {

// Far beyond any volume, and small enough that crossing arithmetic cannot overflow.
constexpr double kMaxCoordinate = 1e15;

void validatePolygon(const std::vector<glm::dvec2>& polygon) {
    if (polygon.size() < 3)
        throw InputError("polygon needs at least 3 vertices, got " +
                         std::to_string(polygon.size()));
    for (size_t i = 0; i < polygon.size(); ++i)
        if (!std::isfinite(polygon[i].x) || !std::isfinite(polygon[i].y) ||
            std::abs(polygon[i].x) > kMaxCoordinate || std::abs(polygon[i].y) > kMaxCoordinate)
            throw InputError("polygon vertex " + std::to_string(i) + " (" +
                             std::to_string(polygon[i].x) + ", " + std::to_string(polygon[i].y) +
                             ") is not finite or beyond +-1e15 voxels");
}

// First integer >= c, clamped to [lo, hi] before conversion (c may be huge).
int64_t ceilClamped(double c, int64_t lo, int64_t hi) {
    const double v = std::ceil(c);
    if (v <= double(lo)) return lo;
    if (v >= double(hi)) return hi;
    return int64_t(v);
}

void validateEdit(const Mask& mask, const SliceEdit& edit) {
    if (edit.z < 0 || edit.z >= mask.dim(2))
        throw InputError("slice edit z = " + std::to_string(edit.z) + " is outside the volume " +
                         formatDims(mask.dims()) + " (valid: 0 <= z < " +
                         std::to_string(mask.dim(2)) + ")");
    validatePolygon(edit.polygon);
}

void applyValidated(Mask& mask, const SliceEdit& edit) {
    for (const Span& s : polygonSpans(edit.polygon, mask.dim(0), mask.dim(1))) {
        uint64_t* row = mask.row(s.y, edit.z);
        for (int64_t w = s.x0 >> 6; w <= (s.x1 - 1) >> 6; ++w) {
            const int64_t lo = std::max(s.x0 - 64 * w, int64_t(0));
            const int64_t hi = std::min(s.x1 - 64 * w, int64_t(64));  // exclusive, in (lo, 64]
            const uint64_t bits =
                (hi == 64 ? ~uint64_t(0) : (uint64_t(1) << hi) - 1) & ~((uint64_t(1) << lo) - 1);
            row[w] = edit.mode == EditMode::Add ? (row[w] | bits) : (row[w] & ~bits);
        }
    }
}

}  // namespace

std::vector<Span> polygonSpans(const std::vector<glm::dvec2>& polygon, int64_t width,
                               int64_t height) {
    validatePolygon(polygon);
    if (width < 0 || height < 0)
        throw InputError("polygon raster size " + std::to_string(width) + "x" +
                         std::to_string(height) + " is negative");
    std::vector<Span> spans;
    if (width == 0 || height == 0) return spans;

    // Edges stored from their lower to their upper end point; horizontal edges never cross.
    struct Edge {
        glm::dvec2 lo, hi;
    };
    std::vector<Edge> edges;
    double yMin = polygon[0].y, yMax = polygon[0].y;
    for (size_t i = 0; i < polygon.size(); ++i) {
        const glm::dvec2 a = polygon[i], b = polygon[(i + 1) % polygon.size()];
        yMin = std::min(yMin, a.y);
        yMax = std::max(yMax, a.y);
        if (a.y == b.y) continue;
        edges.push_back(a.y < b.y ? Edge{a, b} : Edge{b, a});
    }
    std::vector<double> xs;
    // Scanlines that can cross an edge: yMin <= y < yMax.
    for (int64_t y = ceilClamped(yMin, 0, height); y < height && double(y) < yMax; ++y) {
        const double fy = double(y);
        xs.clear();
        for (const Edge& e : edges)
            if (e.lo.y <= fy && fy < e.hi.y)
                xs.push_back(e.lo.x + ((fy - e.lo.y) * (e.hi.x - e.lo.x)) / (e.hi.y - e.lo.y));
        std::sort(xs.begin(), xs.end());
        for (size_t k = 0; k + 1 < xs.size(); k += 2) {
            // Inside: c_2k <= x < c_2k+1, i.e. x in [ceil(c_2k), ceil(c_2k+1)).
            const int64_t a = ceilClamped(xs[k], 0, width), b = ceilClamped(xs[k + 1], 0, width);
            if (a >= b) continue;
            if (!spans.empty() && spans.back().y == y && spans.back().x1 >= a)
                spans.back().x1 = std::max(spans.back().x1, b);  // touching pairs merge
            else
                spans.push_back({y, a, b});
        }
    }
    return spans;
}

void applySliceEdit(Mask& mask, const SliceEdit& edit) {
    validateEdit(mask, edit);
    applyValidated(mask, edit);
}

Mask applySliceEdits(const Mask& mask, const std::vector<SliceEdit>& edits) {
    for (const SliceEdit& e : edits) validateEdit(mask, e);
    Mask out = mask;
    for (const SliceEdit& e : edits) applyValidated(out, e);
    return out;
}

}  // namespace cryoatlas::segment
