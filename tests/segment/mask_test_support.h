// Helpers for the segment tests: random masks of a given density, and rotations for ellipsoids.
#pragma once

#include <random>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "atlas/core/mask.h"

namespace cryoatlas::segment {

/// Each voxel set with probability `density`, from a fixed seed.
inline Mask randomMask(const Dims& dims, double density, uint64_t seed) {
    Mask m(dims);
    std::mt19937_64 rng(seed);
    std::bernoulli_distribution on(density);
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x)
                if (on(rng)) m.set(x, y, z, true);
    return m;
}

/// Sets every voxel whose centre lies within r voxels of `centre` (voxel coordinates).
inline void paintSphere(Mask& m, const glm::dvec3& centre, double r) {
    const Dims& dims = m.dims();
    for (int64_t z = 0; z < dims[2]; ++z)
        for (int64_t y = 0; y < dims[1]; ++y)
            for (int64_t x = 0; x < dims[0]; ++x) {
                const glm::dvec3 d = glm::dvec3(double(x), double(y), double(z)) - centre;
                if (d.x * d.x + d.y * d.y + d.z * d.z <= r * r) m.set(x, y, z, true);
            }
}

/// Rotation by az about z, then ay about y, then ax about x (radians).
inline glm::dmat3 rotation(double ax, double ay, double az) {
    glm::dmat4 m = glm::rotate(glm::dmat4(1.0), az, glm::dvec3(0, 0, 1));
    m = glm::rotate(m, ay, glm::dvec3(0, 1, 0));
    m = glm::rotate(m, ax, glm::dvec3(1, 0, 0));
    return glm::dmat3(m);
}

}  // namespace cryoatlas::segment
