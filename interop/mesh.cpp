#include "interop/mesh.h"

#include <algorithm>

#include <openvdb/tools/Filter.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/ValueTransformer.h>
#include <openvdb/tools/VolumeToMesh.h>

#include "atlas/core/mask_grid.h"

namespace cryoatlas::interop {

TriangleMesh meshFromMask(const Mask& mask, const MeshOptions& options) {
    TriangleMesh out;
    if (mask.count() == 0) return out;
    const openvdb::MaskGrid::Ptr m = gridFromMask(mask, options.threaded);
    openvdb::FloatGrid::Ptr g = openvdb::FloatGrid::create(0.0f);
    g->setTransform(transformFromGeometry(mask.geometry()));
    g->tree().topologyUnion(m->tree());
    g->tree().voxelizeActiveTiles(options.threaded);
    openvdb::tools::foreach (
        g->beginValueOn(), [](const openvdb::FloatGrid::ValueOnIter& it) { it.setValue(-1.0f); },
        options.threaded);
    // Room outside the surface for the blur and for the mesher's neighbourhood.
    openvdb::tools::dilateActiveValues(g->tree(), 1 + options.smoothing,
                                       openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::IGNORE_TILES);
    if (options.smoothing > 0) {
        openvdb::tools::Filter<openvdb::FloatGrid> filter(*g);
        filter.setGrainSize(options.threaded ? 1 : 0);
        filter.gaussian(1, options.smoothing);
    }
    // Blurring moves a convex surface inwards (by about sigma^2 times its curvature), so the
    // smoothed surface takes the iso-value that keeps as many voxels inside as the mask has:
    // the count-th smallest value (the inside is negative). Without smoothing it is -0.5.
    double iso = -0.5;
    if (options.smoothing > 0) {
        std::vector<float> values;
        values.reserve(size_t(g->activeVoxelCount()));
        for (auto it = g->cbeginValueOn(); it; ++it) values.push_back(*it);
        const size_t k = size_t(mask.count());
        if (k < values.size()) {
            std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(k), values.end());
            const float above = values[k];
            const float below =
                *std::max_element(values.begin(), values.begin() + std::ptrdiff_t(k));
            iso = 0.5 * (double(below) + double(above));
        }
    }
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*g, points, triangles, quads, iso, 0.0, true);
    out.points.reserve(points.size());
    for (const auto& p : points) out.points.emplace_back(p.x(), p.y(), p.z());
    out.triangles.reserve(triangles.size() + 2 * quads.size());
    for (const auto& t : triangles) out.triangles.push_back({t[0], t[1], t[2]});
    for (const auto& q : quads) {
        out.triangles.push_back({q[0], q[1], q[2]});
        out.triangles.push_back({q[0], q[2], q[3]});
    }
    return out;
}

std::vector<glm::vec3> vertexNormals(const TriangleMesh& mesh) {
    std::vector<glm::vec3> normals(mesh.points.size(), glm::vec3(0.0f));
    for (const auto& t : mesh.triangles) {
        const glm::vec3 n = glm::cross(mesh.points[t[1]] - mesh.points[t[0]],
                                       mesh.points[t[2]] - mesh.points[t[0]]);
        for (uint32_t i : t) normals[i] += n;
    }
    for (auto& n : normals) {
        const float len = glm::length(n);
        n = len > 0.0f ? n / len : glm::vec3(0.0f, 0.0f, 1.0f);
    }
    return normals;
}

MeshCheck checkMesh(const TriangleMesh& mesh) {
    MeshCheck c;
    // Directed edges (a, b) of every triangle, sorted so that an edge and its reverse meet.
    std::vector<std::pair<uint64_t, int>> edges;  // undirected key, +1 for a<b, -1 for a>b
    edges.reserve(mesh.triangles.size() * 3);
    double six = 0.0;
    // Relative to one vertex, so a large world offset does not cancel the volume's digits.
    const glm::dvec3 ref = mesh.points.empty() ? glm::dvec3(0.0) : glm::dvec3(mesh.points[0]);
    for (const auto& t : mesh.triangles) {
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
            const uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
            edges.emplace_back(key, a < b ? 1 : -1);
        }
        const glm::dvec3 p0 = glm::dvec3(mesh.points[t[0]]) - ref,
                         p1 = glm::dvec3(mesh.points[t[1]]) - ref,
                         p2 = glm::dvec3(mesh.points[t[2]]) - ref;
        six += glm::dot(p0, glm::cross(p1, p2));
    }
    c.volumeMm3 = six / 6.0;
    std::sort(edges.begin(), edges.end());
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        int forward = 0, backward = 0;
        for (; j < edges.size() && edges[j].first == edges[i].first; ++j)
            (edges[j].second > 0 ? forward : backward) += 1;
        ++c.edges;
        const size_t uses = j - i;
        if (uses == 1)
            ++c.boundaryEdges;
        else if (uses > 2)
            ++c.nonManifoldEdges;
        else if (forward != 1 || backward != 1)
            ++c.misorientedEdges;
        i = j;
    }
    return c;
}

}  // namespace cryoatlas::interop
