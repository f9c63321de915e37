// Helpers for the segment tests: the shared mask helpers, and rotations for ellipsoids.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "atlas/core/mask.h"
#include "support/mask_support.h"

namespace cryoatlas::segment {

using test::paintSphere;
using test::randomMask;

/// Rotation by az about z, then ay about y, then ax about x (radians).
inline glm::dmat3 rotation(double ax, double ay, double az) {
    glm::dmat4 m = glm::rotate(glm::dmat4(1.0), az, glm::dvec3(0, 0, 1));
    m = glm::rotate(m, ay, glm::dvec3(0, 1, 0));
    m = glm::rotate(m, ax, glm::dvec3(1, 0, 0));
    return glm::dmat3(m);
}

}  // namespace cryoatlas::segment
