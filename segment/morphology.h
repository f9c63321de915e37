// Binary morphology on bit-packed masks: dilate, erode, open, close with the elements of
// structuring_element.h.
//
// Algorithm. An element is resolved once into x-intervals per (dy, dz) offset (ElementRuns). The
// dilation of row (y, z) is then the OR over those offsets of source row (y + dy, z + dz) dilated
// along x by its interval [-h, h]. Dilation along x distributes over OR, so offsets that share a
// half width are ORed first as whole 64-bit words and dilated along x once: shifts with carries
// between neighbouring words, by doubling (O(log h) passes) for wide intervals and by a fused
// three-shift expression for h = 1, the common case. Rows of a slice are contiguous, so for one
// offset the source rows of a whole output slice are one block: each offset group is a few long,
// vectorised passes that read up to four source blocks at once, not a loop per row. A radius-1
// element thus costs 5 to 9 word reads and one shift pass per output word, 64 voxels at a time,
// with no per-voxel branches. The 6-, 18- and 26-elements of integer radius r >= 4 (in voxels)
// run as r passes of the unit element (the same set by definition, also at the border); balls
// and millimetre radii cost O(r^2) (dy, dz) runs per output word, and elements of more than 2^17
// runs are refused (a van Herk/Gil-Werman or distance-transform path would lift that; recipe
// radii are small). Every output slice is computed from the unchanged source, so the result does
// not depend on threads; slices are processed through parallelChunks.
//
// Erosion is the dual: erode(A) = complement(dilate(complement(A))), the elements all being
// symmetric. The complement is taken inside the volume only, and that fixes the border
// convention, the one of ITK's binary filters (BoundaryToForeground for erosion):
//   voxels outside the volume take no part: dilation never grows anything in from outside, and
//   erosion does not erode from the volume border (an object cut by the border keeps its cut
//   face). Then close(A) contains A and open(A) is contained in A for every mask, also at the
//   border, which is what a curator cleaning an organ cut by the field of view expects.
// Voxels inside the volume are treated identically everywhere; only offsets that leave the volume
// are ignored.
#pragma once

#include <string>

#include "atlas/core/mask.h"
#include "segment/structuring_element.h"

namespace cryoatlas::segment {

enum class MorphologyOp { Erode, Dilate, Open, Close };

/// "erode", "dilate", "open", "close" (and the inverse; InputError naming the valid names).
std::string morphologyOpName(MorphologyOp op);
MorphologyOp morphologyOpFromName(const std::string& name);

/// Dilation of `mask` by `element` (radius in voxels, or in mm using mask.geometry().spacing).
/// Outside the volume counts as background. Threaded over slices; the result does not depend on
/// threading. Throws InputError on a negative or non-finite radius, a bad spacing (mm only), or
/// an element of more than 2^17 x-runs within the volume (a ball of radius ~200 voxels).
Mask dilateMask(const Mask& mask, const StructuringElement& element, bool threaded = true);

/// Erosion of `mask` by `element`; offsets that leave the volume are ignored, so the volume
/// border does not erode (see the file comment). Threading and errors as dilateMask.
Mask erodeMask(const Mask& mask, const StructuringElement& element, bool threaded = true);

/// Opening: dilate(erode(mask)). Removes parts thinner than the element. As dilateMask.
Mask openMask(const Mask& mask, const StructuringElement& element, bool threaded = true);

/// Closing: erode(dilate(mask)). Fills holes and gaps smaller than the element. As dilateMask.
Mask closeMask(const Mask& mask, const StructuringElement& element, bool threaded = true);

/// One of the four operations by value (how a recipe step names it). As dilateMask.
Mask applyMorphology(const Mask& mask, MorphologyOp op, const StructuringElement& element,
                     bool threaded = true);

}  // namespace cryoatlas::segment
