#include "segment/region_shape.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "atlas/core/error.h"
#include "atlas/core/parallel.h"

namespace cryoatlas::segment {

namespace {

std::string formatPoint(const glm::dvec3& p) {
    return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ", " + std::to_string(p.z) +
           ")";
}

void requireFinite(const glm::dvec3& p, const std::string& what) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw InputError(what + " " + formatPoint(p) + " must be finite");
}

void requireRadius(double r, const std::string& what) {
    if (!std::isfinite(r) || r < 0.0)
        throw InputError(what + " must be finite and >= 0 mm, got " + std::to_string(r));
}

// Sets bits x0 <= x < x1 of a row.
void setSpan(uint64_t* row, int64_t x0, int64_t x1) {
    for (int64_t w = x0 >> 6; x0 < x1 && w <= (x1 - 1) >> 6; ++w) {
        const int64_t lo = std::max(x0 - 64 * w, int64_t(0));
        const int64_t hi = std::min(x1 - 64 * w, int64_t(64));
        row[w] |= (hi == 64 ? ~uint64_t(0) : (uint64_t(1) << hi) - 1) & ~((uint64_t(1) << lo) - 1);
    }
}

// The inclusive voxel range of a world box's image in voxel space (its eight corners mapped
// through voxelFromWorld), one voxel wider on each side, clipped to the volume; empty when
// lo > hi on some axis.
struct VoxelRange {
    Dims lo{0, 0, 0}, hi{-1, -1, -1};
    bool empty() const { return hi[0] < lo[0] || hi[1] < lo[1] || hi[2] < lo[2]; }
};

VoxelRange voxelRange(const Dims& dims, const Geometry& g, const glm::dvec3& worldLo,
                      const glm::dvec3& worldHi) {
    const glm::dmat4 voxelFromWorld = g.voxelFromWorld();
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    VoxelRange r;
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 w((c & 1) ? worldHi.x : worldLo.x, (c & 2) ? worldHi.y : worldLo.y,
                           (c & 4) ? worldHi.z : worldLo.z);
        const glm::dvec3 v(voxelFromWorld * glm::dvec4(w, 1.0));
        if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
            // A shape of ~1e300 mm overflows here: scan the whole volume, the test per voxel
            // still decides.
            r.hi = {dims[0] - 1, dims[1] - 1, dims[2] - 1};
            return r;
        }
        lo = glm::min(lo, v);
        hi = glm::max(hi, v);
    }
    for (int k = 0; k < 3; ++k) {
        const double a = std::ceil(lo[k] - 1.0), b = std::floor(hi[k] + 1.0);
        if (a > double(dims[k] - 1) || b < 0.0) return VoxelRange{};
        r.lo[k] = int64_t(std::max(a, 0.0));
        r.hi[k] = int64_t(std::min(b, double(dims[k] - 1)));
    }
    return r;
}

// The rows' first and end z in a volume of `dims` (UsageError unless 0 <= z0 <= z1 <= dims.z),
// and the empty mask of those rows, on their sub-grid.
struct RowsMask {
    int64_t z0, z1;
    Mask mask;
};
RowsMask rowsMask(const Dims& dims, const Geometry& g, ZRows rows) {
    const int64_t z1 = rowsEnd(rows, dims[2]);
    return {rows.z0, z1, Mask({dims[0], dims[1], z1 - rows.z0}, subGridGeometry(g, {0, 0, rows.z0}))};
}

// Sets every voxel of `range` (within the rows) whose centre's world position satisfies
// inside(p).
template <typename Inside>
Mask fillRegion(const Dims& dims, const Geometry& g, VoxelRange range, ZRows zRows,
                Inside&& inside) {
    RowsMask rm = rowsMask(dims, g, zRows);
    Mask& out = rm.mask;
    range.lo[2] = std::max(range.lo[2], rm.z0);
    range.hi[2] = std::min(range.hi[2], rm.z1 - 1);
    if (out.empty() || range.empty()) return out;
    const glm::dmat4 worldFromVoxel = g.worldFromVoxel();
    const int64_t rowsY = range.hi[1] - range.lo[1] + 1;
    const int64_t rows = rowsY * (range.hi[2] - range.lo[2] + 1);
    parallelFor(0, rows, 16, [&](int64_t r) {
        const int64_t y = range.lo[1] + r % rowsY, z = range.lo[2] + r / rowsY;
        uint64_t* row = out.row(y, z - rm.z0);
        for (int64_t x = range.lo[0]; x <= range.hi[0]; ++x) {
            const glm::dvec3 p(worldFromVoxel * glm::dvec4(double(x), double(y), double(z), 1.0));
            if (inside(p)) row[x >> 6] |= uint64_t(1) << (x & 63);
        }
    });
    return out;
}

}  // namespace

Mask voxelBoxRegion(const Dims& dims, const Geometry& g, const VoxelIndex& lo,
                    const VoxelIndex& hi, ZRows rows) {
    g.validate("voxel box region: geometry");
    for (int k = 0; k < 3; ++k)
        if (lo[size_t(k)] > hi[size_t(k)])
            throw InputError("voxel box region: corner lo must be <= hi on every axis, got " +
                             std::to_string(lo[size_t(k)]) + " > " + std::to_string(hi[size_t(k)]) +
                             " on axis " + "xyz"[k]);
    RowsMask rm = rowsMask(dims, g, rows);
    Dims a{}, b{};
    for (size_t k = 0; k < 3; ++k) {
        a[k] = std::max<int64_t>(lo[k], 0);
        b[k] = std::min<int64_t>(hi[k], dims[k] - 1);
    }
    a[2] = std::max(a[2], rm.z0);
    b[2] = std::min(b[2], rm.z1 - 1);
    for (size_t k = 0; k < 3; ++k)
        if (a[k] > b[k]) return std::move(rm.mask);
    for (int64_t z = a[2]; z <= b[2]; ++z)
        for (int64_t y = a[1]; y <= b[1]; ++y) setSpan(rm.mask.row(y, z - rm.z0), a[0], b[0] + 1);
    return std::move(rm.mask);
}

Mask worldBoxRegion(const Dims& dims, const Geometry& g, const glm::dvec3& lo,
                    const glm::dvec3& hi, ZRows rows) {
    g.validate("world box region: geometry");
    requireFinite(lo, "world box region: corner lo");
    requireFinite(hi, "world box region: corner hi");
    for (int k = 0; k < 3; ++k)
        if (lo[k] > hi[k])
            throw InputError("world box region: corner lo must be <= hi on every axis, got " +
                             std::to_string(lo[k]) + " > " + std::to_string(hi[k]) +
                             " mm on axis " + "xyz"[k]);
    return fillRegion(dims, g, voxelRange(dims, g, lo, hi), rows, [&](const glm::dvec3& p) {
        return lo.x <= p.x && p.x <= hi.x && lo.y <= p.y && p.y <= hi.y && lo.z <= p.z &&
               p.z <= hi.z;
    });
}

Mask sphereRegion(const Dims& dims, const Geometry& g, const glm::dvec3& centre, double radiusMm,
                  ZRows rows) {
    g.validate("sphere region: geometry");
    requireFinite(centre, "sphere region: centre");
    requireRadius(radiusMm, "sphere region: radius");
    const double r2 = radiusMm * radiusMm;
    const glm::dvec3 reach(radiusMm);
    return fillRegion(dims, g, voxelRange(dims, g, centre - reach, centre + reach), rows,
                      [&](const glm::dvec3& p) {
                          const glm::dvec3 d = p - centre;
                          return glm::dot(d, d) <= r2;
                      });
}

Mask cylinderRegion(const Dims& dims, const Geometry& g, const glm::dvec3& p0, const glm::dvec3& p1,
                    double radiusMm, ZRows rows) {
    g.validate("cylinder region: geometry");
    requireFinite(p0, "cylinder region: end p0");
    requireFinite(p1, "cylinder region: end p1");
    requireRadius(radiusMm, "cylinder region: radius");
    const glm::dvec3 ab = p1 - p0;
    const double len2 = glm::dot(ab, ab);
    if (!(len2 > 0.0) || !std::isfinite(len2))
        throw InputError("cylinder region: ends p0 " + formatPoint(p0) + " and p1 " +
                         formatPoint(p1) + " must differ (and be closer than 1e150 mm)");
    // The end disks reach r * sqrt(1 - a_k^2) along world axis k (a = unit axis).
    glm::dvec3 reach;
    for (int k = 0; k < 3; ++k)
        reach[k] = radiusMm * std::sqrt(std::max(0.0, 1.0 - ab[k] * ab[k] / len2));
    const double r2 = radiusMm * radiusMm;
    return fillRegion(dims, g,
                      voxelRange(dims, g, glm::min(p0, p1) - reach, glm::max(p0, p1) + reach), rows,
                      [&](const glm::dvec3& p) {
                          const glm::dvec3 d = p - p0;
                          const double t = glm::dot(d, ab);
                          if (t < 0.0 || t > len2) return false;
                          const glm::dvec3 e = d - (t / len2) * ab;
                          return glm::dot(e, e) <= r2;
                      });
}

}  // namespace cryoatlas::segment
