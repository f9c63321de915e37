// Surface meshes of entries, in world millimetres. The mask becomes a float occupancy grid in the
// source's index space with the source's world transform: -1 inside, 0 outside, optionally
// smoothed by Gaussian passes (OpenVDB's tools::Filter, over a band dilated so the blur has room),
// and OpenVDB's tools::volumeToMesh extracts an iso-surface (sign flipped so the inside is
// negative as in a level set and the faces point out), without adaptivity, quads split into two
// triangles. Unsmoothed, the iso-value is -0.5, the 0.5 crossing of the occupancy. A blur shrinks
// convex shapes (a sphere of 7 to 18 voxels radius lost 7% of its volume per pass at -0.5), so a
// smoothed grid takes the iso-value that leaves exactly the mask's voxel count inside it. The
// surface lies between voxel centres, so it encloses about the voxels' volume; the grid's
// background is outside, so the mesh is closed. Vertices come out in world mm through the grid
// transform (anisotropic spacing, origin and registration included).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "atlas/core/mask.h"

namespace cryoatlas::interop {

struct TriangleMesh {
    std::vector<glm::vec3> points;                   ///< world mm
    std::vector<std::array<uint32_t, 3>> triangles;  ///< counter-clockwise seen from outside
};

struct MeshOptions {
    int smoothing = 1;     ///< Gaussian passes (width 1 voxel) over the occupancy; 0: none
    bool threaded = true;  ///< TBB inside OpenVDB; the mesh does not depend on it
};

/// The closed surface of the mask in world mm (empty for an empty mask). Throws UsageError when
/// a dimension exceeds OpenVDB's int32 coordinates.
TriangleMesh meshFromMask(const Mask& mask, const MeshOptions& options = {});

/// Area-weighted unit vertex normals, one per point (the sum of the cross products of the faces
/// around it; +z where they cancel): the NORMAL attribute of the glTF export. Single-threaded;
/// O(triangles).
std::vector<glm::vec3> vertexNormals(const TriangleMesh& mesh);

struct MeshCheck {
    int64_t edges = 0;
    int64_t boundaryEdges = 0;     ///< used by one triangle
    int64_t nonManifoldEdges = 0;  ///< used by more than two
    int64_t misorientedEdges = 0;  ///< two triangles that run the edge the same way
    double volumeMm3 = 0.0;        ///< enclosed volume (divergence theorem), signed
    bool closed() const {
        return boundaryEdges == 0 && nonManifoldEdges == 0 && misorientedEdges == 0;
    }
};

/// Edge topology and enclosed volume. Single-threaded; O(triangles log triangles).
MeshCheck checkMesh(const TriangleMesh& mesh);

}  // namespace cryoatlas::interop
