// Margins and shells: growing or shrinking a mask by a distance in millimetres, in O(voxels)
// whatever the distance.
//
// Definition. Growing by d sets every voxel whose centre lies within d of the centre of a set
// voxel, Euclidean in mm with the mask's spacing (anisotropic voxels honoured); shrinking is the
// dual (see marginMask). This is exactly dilateMask / erodeMask with StructuringElement::ball(d,
// mm), including that element's 1e-9 relative tolerance on the radius and its border convention,
// but those cost O(d^2) row operations per output word, and refuse balls of radius beyond ~200
// voxels.
//
// Algorithm. An exact squared Euclidean distance transform, thresholded at (d (1 + 1e-9))^2 and
// computed separably, x then y then z, with the per-axis weight spacing[a]^2. The squared
// distance of a voxel from a source voxel is formed as ((dx sx)^2 + (dy sy)^2) + (dz sz)^2 in
// double, the very expression of the ball's membership test, so the threshold agrees with the
// morphology bit for bit. Offsets beyond d along an axis cannot be within d, so the volume is
// processed in halo tiles (halo_tiles.h) with a halo of floor(d / spacing[a]) voxels: each tile
// computes the transform of its haloed box, keeping only its interior x after the x pass and its
// interior y after the y pass, and thresholds its interior into whole words of the output. There
// is never a full-volume array of doubles, only one tile buffer (8 MiB budget) per worker.
//   x pass: per row, the distance to the nearest source along x from the nearest source bits on
//     either side (whole words of sources or of nothing in reach are settled at once).
//   y and z passes: for a halo of up to 32 voxels, the minimum over the 2 h + 1 offsets, taken
//     over whole rows or slices at a time (vectorised); beyond, the lower envelope of parabolas
//     (Felzenszwalb and Huttenlocher 2012; Meijster et al. 2000), O(1) per value, without
//     divisions (fractions compared cross-multiplied). The envelope only chooses the source:
//     the value is then formed by the exact expression from the chosen source and from its
//     neighbours on the envelope, so rounding in the intersections matters only where two
//     sources tie to within rounding, and there both are evaluated.
// Values above the threshold are dropped as soon as they appear (adding a square never brings
// them back), which empties most candidates early; tiles whose haloed box holds no source, or
// whose interior is already decided, are settled by a word scan. Every voxel's result is the exact
// test on the same double values whichever tile computes it, so the result does not depend on
// the tiling or on threads.
//
// For distances up to some 50 to 100 voxels the bit-parallel dilateMask / erodeMask, 64 voxels
// per word operation, is faster than any per-voxel transform, and its result is by definition
// the same; so marginMask estimates both costs (the morphology's from the x-runs of the ball
// times the output words, the transform's from the tile chooser's estimate) and runs the
// cheaper. Measured with one thread on masks of random balls: 256^3, 35 ms against 190 ms at 10
// voxels, 0.43 s against 0.60 s at 40, 1.0 s against 0.69 s at 60, 3.5 s against 0.84 s at 90;
// 512^3, 2.4 s against 8.5 s at 40, 14.9 s against 12.8 s at 100. The morphology's cost grows
// with the square of the distance (and it refuses balls beyond about 200 voxels), the
// transform's only until its halo spans the volume.
//
// Shells (hollowMask) are differences of margins, for the rind of an organ, a wall of given
// thickness, or a band around a boundary.
#pragma once

#include <string>

#include "atlas/core/mask.h"

namespace cryoatlas::segment {

/// Grows (distanceMm > 0) or shrinks (distanceMm < 0) `mask` by |distanceMm| millimetres,
/// Euclidean with the mask's spacing (anisotropic honoured). Growing sets every voxel whose
/// centre lies within |d| of the centre of a set voxel; shrinking keeps the set voxels whose
/// centre is farther than |d| from every unset voxel inside the volume (voxels outside the volume
/// do not shrink the mask: the border convention of erodeMask). The result equals dilateMask /
/// erodeMask with StructuringElement::ball(|d|, RadiusUnit::Millimetres) (same 1e-9 relative
/// radius tolerance) at any distance, in O(voxels) whatever the distance (small distances go to
/// the morphology itself, which is faster there; see the file comment). 0 is the identity. The
/// result keeps the mask's geometry. Threaded over fixed tiles; identical for any thread count.
/// InputError for a non-finite distance or a spacing that is not finite and positive.
Mask marginMask(const Mask& mask, double distanceMm, bool threaded = true);

enum class ShellSide { Inside, Outside, Centred };

/// "inside", "outside", "centred" (and the inverse; InputError naming the valid names).
std::string shellSideName(ShellSide side);
ShellSide shellSideFromName(const std::string& name);

/// A shell of thickness `thicknessMm` (mm, > 0) along the boundary of `mask`: Inside = mask minus
/// marginMask(mask, -t); Outside = marginMask(mask, +t) minus mask; Centred = marginMask(+t/2)
/// minus marginMask(-t/2). Distances are between voxel centres, so a shell thinner than a voxel
/// spacing (t/2 for Centred) may be empty. Threading as marginMask. InputError for a thickness
/// <= 0 or not finite, and as marginMask.
Mask hollowMask(const Mask& mask, double thicknessMm, ShellSide side, bool threaded = true);

namespace detail {

/// How marginMask computes, for tests and measurements; the defaults are what marginMask uses.
/// Every setting gives the same result.
struct MarginTuning {
    Dims tileSize{0, 0, 0};       ///< tile interior (x a multiple of 64); {0, 0, 0}: chosen
    int64_t windowMaxHalo = -1;   ///< window passes up to this halo (voxels); -1: the default
    bool allowMorphology = true;  ///< cheap balls go to dilateMask / erodeMask (chosen tiles only)
};

/// marginMask with explicit tuning. UsageError for a bad tile size. As marginMask otherwise.
Mask marginMaskTuned(const Mask& mask, double distanceMm, const MarginTuning& tuning,
                     bool threaded = true);

}  // namespace detail

}  // namespace cryoatlas::segment
