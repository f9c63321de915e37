#include "atlas/core/geometry.h"

#include <cmath>

#include "atlas/core/error.h"

namespace cryoatlas {

glm::dmat4 Geometry::scannerFromVoxel() const {
    glm::dmat4 m(1.0);
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) m[c][r] = direction[c][r] * spacing[c];
    m[3] = glm::dvec4(origin, 1.0);
    return m;
}

glm::dmat4 Geometry::worldFromVoxel() const { return registration * scannerFromVoxel(); }

glm::dmat4 Geometry::voxelFromWorld() const { return glm::inverse(worldFromVoxel()); }

Geometry subGridGeometry(const Geometry& g, const Dims& begin) {
    Geometry out = g;
    out.origin = g.origin + g.direction * (g.spacing * glm::dvec3(double(begin[0]), double(begin[1]),
                                                                 double(begin[2])));
    return out;
}

double Geometry::voxelVolumeMm3() const {
    return std::abs(glm::determinant(glm::dmat3(worldFromVoxel())));
}

static bool finite(const glm::dmat4& m) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(m[c][r])) return false;
    return true;
}

void Geometry::validate(const std::string& what) const {
    for (int a = 0; a < 3; ++a) {
        if (!std::isfinite(spacing[a]) || spacing[a] <= 0.0)
            throw InputError(what + ": spacing must be finite and > 0 mm on every axis, got " +
                             std::to_string(spacing[a]) + " on axis " + "xyz"[a]);
        if (!std::isfinite(origin[a]))
            throw InputError(what + ": origin must be finite on every axis");
    }
    const double det = glm::determinant(direction);
    if (!std::isfinite(det) || std::abs(std::abs(det) - 1.0) > 1e-3)
        throw InputError(what + ": axis directions must be unit and orthogonal (|det| = 1), got " +
                         std::to_string(det));
    if (!finite(registration) || std::abs(glm::determinant(registration)) < 1e-12)
        throw InputError(what + ": registration transform must be finite and invertible");
}

std::string formatDims(const Dims& d) {
    return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

}  // namespace cryoatlas
