// A source volume as the renderer samples it: the voxels (owned, or a read-only view such as a
// memory-mapped blob, so that only the pages that rays touch are ever read from disk), their
// geometry, and a record of which 8^3 bricks were sampled (for the "bytes read" report).
//
// Samples are trilinear in voxel index space (voxel centres at integers), with the volume
// clamped at its border, in the volume's own units: 8-bit RGB triples, or raw scalars (uint8,
// uint16 or float). Gradients are central differences one voxel apart of the field averaged over
// the 8 points p +- 0.75 voxel (as the mask's normals, entry_grid.h), in units per voxel along
// each index axis: plain central differences of the trilinear field tilt normals towards the
// axes across a one-voxel partial-volume edge (5.1 degrees mean on a sphere, against 3.6).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "atlas/core/volume.h"

namespace cryoatlas::render {

class SourceField {
public:
    /// A view of `voxels` (dims, x fastest, of `type`), kept alive by `owner`. Throws UsageError
    /// when a dimension is below 1 or voxels is null.
    SourceField(std::string name, VoxelType type, const Dims& dims, const Geometry& geometry,
                const void* voxels, std::shared_ptr<const void> owner);
    /// Owns a copy-free move of the volume.
    static std::shared_ptr<SourceField> fromVolume(std::string name, AnyVolume volume);

    const std::string& name() const { return mName; }
    VoxelType type() const { return mType; }
    bool isColour() const { return mType == VoxelType::Rgb8; }
    const Dims& dims() const { return mDims; }
    const Geometry& geometry() const { return mGeometry; }
    const glm::dmat4& worldFromVoxel() const { return mWorldFromVoxel; }
    const glm::dmat4& voxelFromWorld() const { return mVoxelFromWorld; }

    /// Trilinear colour at index position p (8-bit units, clamped at the border). RGB only.
    /// Thread-safe (marks the bricks it reads with relaxed atomics).
    glm::dvec3 colour(const glm::dvec3& p) const;
    /// Trilinear scalar at index position p (raw units; for RGB, the mean of the channels).
    double scalar(const glm::dvec3& p) const;
    /// The gradient (see the file comment) per index axis: per channel for colour (columns r, g,
    /// b), or of the scalar.
    glm::dmat3 colourGradient(const glm::dvec3& p) const;
    glm::dvec3 scalarGradient(const glm::dvec3& p) const;

    /// Number of distinct 8^3 bricks sampled so far, and their bytes (what a bricked reader would
    /// have read).
    int64_t bricksTouched() const;
    int64_t bytesTouched() const;
    /// The 8^3 bricks sampled so far, as brick coordinates (x, y, z index / 8), in brick order.
    std::vector<Dims> touchedBricks() const;
    /// Total bytes of the voxels.
    int64_t bytes() const;
    /// The voxels themselves (dims, x fastest, of type()), for readers that take whole slices
    /// (the slice views); reading them is not recorded as touched.
    const void* voxels() const { return mVoxels; }

    static constexpr double kGradientHalfWidth = 0.75;

private:
    template <typename T> double scalarAt(const glm::dvec3& p) const;
    void touch(int64_t x, int64_t y, int64_t z) const;
    void touchStencil(int64_t x0, int64_t y0, int64_t z0, int64_t x1, int64_t y1, int64_t z1) const;

    std::string mName;
    VoxelType mType;
    Dims mDims;
    Geometry mGeometry;
    glm::dmat4 mWorldFromVoxel{1.0}, mVoxelFromWorld{1.0};
    const void* mVoxels = nullptr;
    std::shared_ptr<const void> mOwner;
    Dims mBricks{0, 0, 0};
    mutable std::unique_ptr<std::atomic<uint64_t>[]> mTouched;
    int64_t mTouchedWords = 0;
};

}  // namespace cryoatlas::render
