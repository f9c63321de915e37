// Structuring elements for binary morphology, as sets of integer voxel offsets d = (dx, dy, dz).
// Every shape is the unit ball of a norm, measured either in voxels or in world millimetres:
//   Face6      : |dx'| + |dy'| + |dz'| <= r                       (octahedron, L1)
//   FaceEdge18 : max(|dx'|, |dy'|, |dz'|) <= r and L1 <= 2 r      (cuboctahedron)
//   Full26     : max(|dx'|, |dy'|, |dz'|) <= r                    (box, L-infinity)
//   Ball       : dx'^2 + dy'^2 + dz'^2 <= r^2                     (sphere, L2)
// with d' = d (radius in voxels) or d' = d * spacing (radius in mm, per axis). For an integer
// radius r in voxels the three neighbourhood shapes are exactly r iterations (Minkowski sums) of
// their unit 6-, 18- or 26-neighbourhood, so "6-element of radius 2" means what a morphologist
// expects; in mm, anisotropic spacing gives the matching ellipsoidal (or stretched) element in
// voxels. Radius 0 is the single voxel {0}, the identity.
//
// Every shape is symmetric and convex along x, so for each (dy, dz) the offsets form one interval
// dx in [-h, h]. That is the form morphology consumes (ElementRuns): a dilation is then an OR over
// (dy, dz) of whole bit-packed rows, each dilated along x by shifts. Building the runs is done
// once per operation, outside any per-voxel loop.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace cryoatlas::segment {

enum class ElementShape { Face6, FaceEdge18, Full26, Ball };

enum class RadiusUnit { Voxels, Millimetres };

struct StructuringElement {
    ElementShape shape = ElementShape::Ball;
    double radius = 1.0;  ///< >= 0, finite; in voxels or mm according to `unit`
    RadiusUnit unit = RadiusUnit::Voxels;

    static StructuringElement face6(double r) {
        return {ElementShape::Face6, r, RadiusUnit::Voxels};
    }
    static StructuringElement faceEdge18(double r) {
        return {ElementShape::FaceEdge18, r, RadiusUnit::Voxels};
    }
    static StructuringElement full26(double r) {
        return {ElementShape::Full26, r, RadiusUnit::Voxels};
    }
    static StructuringElement ball(double r, RadiusUnit unit = RadiusUnit::Voxels) {
        return {ElementShape::Ball, r, unit};
    }

    friend bool operator==(const StructuringElement&, const StructuringElement&) = default;
};

/// One x-interval of an element: offsets (dx, dy, dz) for every dx in [-halfWidth, halfWidth].
struct ElementRun {
    int64_t dy = 0;
    int64_t dz = 0;
    int64_t halfWidth = 0;
};

/// An element resolved for a voxel spacing: its runs in (dz, dy) order and its extent per axis
/// (the largest |d| along x, y, z).
struct ElementRuns {
    std::vector<ElementRun> runs;
    int64_t extent[3] = {0, 0, 0};
    /// Number of offsets (voxels) in the element.
    int64_t voxelCount() const;
};

/// "ball r=2 vox", "face6 r=1.5 mm": for messages and logs.
std::string describe(const StructuringElement& element);

/// "face6", "faceedge18", "full26", "ball" (and the inverse; InputError naming the valid names).
std::string elementShapeName(ElementShape shape);
ElementShape elementShapeFromName(const std::string& name);

/// Resolves `element` for a voxel spacing in mm (used only for RadiusUnit::Millimetres). Offsets
/// along an axis are clipped to |d| <= clip[axis] when clip[axis] >= 0 (morphology clips to the
/// volume dims, beyond which offsets cannot change the result). A relative tolerance of 1e-9 on
/// the radius keeps offsets that lie exactly on the element's surface (r = 3 * 0.33 mm includes
/// the third voxel despite rounding). Throws InputError when the radius is negative or not finite,
/// or the spacing is not finite and positive. Single-threaded; O(number of runs).
ElementRuns resolveElement(const StructuringElement& element, const glm::dvec3& spacing,
                           const int64_t clip[3] = nullptr);

/// True when offset d lies in the element (the definition above, same tolerance); the reference
/// that tests compare the runs against. Pure.
bool elementContains(const StructuringElement& element, const glm::dvec3& spacing, int64_t dx,
                     int64_t dy, int64_t dz);

}  // namespace cryoatlas::segment
