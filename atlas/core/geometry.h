// Where a volume sits in the world. Voxel centres are at integer indices (i, j, k); the scanner
// frame places index i at origin + direction * (spacing * i), in millimetres; a registration
// (from landmarks) then maps that scanner frame into the atlas world. All in double precision, so
// an origin at 1e6 mm still resolves a micrometre. Spacing is per axis: the Visible Human male is
// 0.33 x 0.33 x 1 mm.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <glm/glm.hpp>

namespace cryoatlas {

/// Voxel counts along x, y, z (x fastest in memory).
using Dims = std::array<int64_t, 3>;

struct Geometry {
    glm::dvec3 spacing{1.0, 1.0, 1.0};   ///< mm per voxel along each index axis, > 0
    glm::dvec3 origin{0.0, 0.0, 0.0};    ///< scanner-frame mm of voxel (0,0,0)'s centre
    glm::dmat3 direction{1.0};           ///< unit index axes in the scanner frame (columns)
    glm::dmat4 registration{1.0};        ///< world from scanner frame (identity until registered)

    /// Scanner frame mm from voxel index (no registration).
    glm::dmat4 scannerFromVoxel() const;
    /// World mm from voxel index: registration * scannerFromVoxel. Pure, thread-safe.
    glm::dmat4 worldFromVoxel() const;
    /// Voxel index from world mm (inverse of worldFromVoxel).
    glm::dmat4 voxelFromWorld() const;
    /// The world volume of one voxel in mm^3: |det| of its world axes (registration included).
    double voxelVolumeMm3() const;
    /// Throws InputError (naming `what`) unless spacing is finite and positive, origin finite,
    /// direction orthonormal-ish and invertible, and registration finite and invertible.
    void validate(const std::string& what) const;

    friend bool operator==(const Geometry&, const Geometry&) = default;
};

/// The geometry of the sub-grid whose voxel (0, 0, 0) is voxel `begin` of `g`: the same spacing,
/// direction and registration, the origin moved so that every voxel keeps its world position.
Geometry subGridGeometry(const Geometry& g, const Dims& begin);

/// Product of the dims (number of voxels).
inline int64_t voxelCount(const Dims& d) { return d[0] * d[1] * d[2]; }

/// "640x482x136".
std::string formatDims(const Dims& d);

}  // namespace cryoatlas
