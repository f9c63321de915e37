// Smoothing of binary masks.
//
// Binary median. A voxel is set iff more than half of the box of (2 r[a] + 1) voxels per axis
// centred on it is set, voxels outside the volume taking the value of the nearest border voxel:
// the definition of ITK's BinaryMedianImageFilter (ZeroFluxNeumannBoundaryCondition, count >
// size / 2), which curators know. Algorithm: bit-sliced counters on the bit-packed words. A count
// is held as bit planes (plane j holds bit j of the count of 64 voxels per word), so adding two
// counts is a ripple-carry adder made of word operations, 64 voxels at a time. The box sum is
// separable: the x sums of a row are the sums of 2 r.x + 1 copies of the row shifted by -r.x ..
// r.x bits (read from the row extended by r.x copies of its end voxels, which is the clamped
// boundary); the y sums add 2 r.y + 1 of those rows (the first and last rows repeated at the
// border), and the z sums add 2 r.z + 1 of the y-summed slices the same way. Rows of a slice are
// contiguous, so the y additions run as long, vectorised passes over blocks of rows; the y-summed
// slices of the z window sit in a ring of 2 r.z + 1 slots, each computed once per chunk of output
// slices, and the z sums and the final comparison with size / 2 (bit-serial against the constant,
// most significant plane first) run over strips of 256 words that stay in L1. The cost is
// O(r.x + r.y + r.z) word operations per 64 voxels, against O(r.x r.y r.z) per voxel for a direct
// count. Output slices are computed in fixed chunks of z, each from the unchanged input, so the
// result does not depend on threads.
//
// Gaussian (gaussianMask). The 0/1 mask convolved with a Gaussian (truncated at 3 sigma, weights
// normalised) and thresholded at 0.5: a smoothing that rounds corners and removes specks and
// thin threads in proportion to sigma, in mm on anisotropic voxels. Algorithm: the separable
// direct convolution, x then y then z, in float, over halo tiles (halo_tiles.h) with a halo of
// the kernel radius, so there is never a full-volume float array, only one tile buffer per worker
// thread. Every value is summed tap by tap in one fixed order from values that themselves do not
// depend on the tile (the border is clamped by index, not at the tile), and the project compiles
// without floating-point contraction or reassociation (ISO C++ mode, no -ffast-math), so the
// result is identical for any tiling and thread count. Tiles whose haloed box is all clear or all
// set are decided by a word scan, and so are rows of the x pass.
#pragma once

#include <array>
#include <cstdint>

#include <glm/glm.hpp>

#include "atlas/core/mask.h"
#include "segment/structuring_element.h"

namespace cryoatlas::segment {

/// Binary median: a voxel is set iff more than half of the box of (2 r[a] + 1) voxels per axis
/// centred on it is set, voxels outside the volume taking the value of the nearest border voxel:
/// exactly ITK's BinaryMedianImageFilter (ZeroFluxNeumann boundary, count > size/2). Radii in
/// voxels, 0 ..= 65535 (InputError otherwise; radius 0 on every axis is the identity). The result
/// keeps the mask's geometry. Threaded over fixed chunks of z slices; identical for any thread
/// count.
Mask medianMask(const Mask& mask, const std::array<int64_t, 3>& radius, bool threaded = true);

/// Radii per axis of a median of radius `radius` in `unit` (voxels: the same on every axis, which
/// must be an integer; mm: floor(radius / spacing[a] + 1e-9), spacing in mm per voxel). InputError
/// for a negative, non-finite or non-integer voxel radius, a negative or non-finite mm radius, or a
/// spacing that is not finite and positive (mm only). Pure.
std::array<int64_t, 3> medianRadius(double radius, RadiusUnit unit, const glm::dvec3& spacing);

/// Gaussian smoothing of a binary mask: the 0/1 mask convolved with a Gaussian of standard
/// deviation `sigmaMm` (mm; per axis sigmaMm / spacing[a] voxels, kernel truncated at 3 sigma,
/// weights normalised; an axis whose 3 sigma is under one voxel is left as it is), then
/// thresholded: set iff the smoothed value >= 0.5. Voxels outside the volume take the value of
/// the nearest border voxel, so a mask cut by the border keeps its cut face. Computed in float
/// over halo tiles (never a full-volume float array). The result keeps the mask's geometry;
/// threaded over fixed tiles, identical for any thread count and tiling. InputError for a sigma
/// <= 0 or not finite, a spacing that is not finite and positive, or a kernel radius of more
/// than 512 voxels along an axis.
Mask gaussianMask(const Mask& mask, double sigmaMm, bool threaded = true);

namespace detail {

/// gaussianMask with a given tile interior size (x a multiple of 64) instead of the chosen one:
/// the hook for tests that the result does not depend on the tiling. UsageError for a bad size.
Mask gaussianMaskWithTiles(const Mask& mask, double sigmaMm, const Dims& tileSize,
                           bool threaded = true);

}  // namespace detail

}  // namespace cryoatlas::segment
