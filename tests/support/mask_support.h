// Mask helpers shared by the test suites: random masks of a given density and painted spheres.
#pragma once

#include <random>

#include <glm/glm.hpp>

#include "atlas/core/mask.h"

namespace cryoatlas::test {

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

}  // namespace cryoatlas::test
