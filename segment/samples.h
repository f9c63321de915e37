// Colour samples for the ellipsoid fit: the RGB triples of the voxels inside outlines drawn on
// slices of any axis of a colour source. Inclusion follows the project's one polygon rule
// (polygonSpans, through rasterizePolygon), and the order is fixed (outline by outline, rows of
// the slice up, u across), so recollecting the samples from the same outlines gives the same
// list, and the fit the same ellipsoid. On z slices that is the order format-1 recipes used.
#pragma once

#include <string>
#include <vector>

#include "atlas/core/volume.h"
#include "segment/recipe.h"

namespace cryoatlas::segment {

/// The triples inside the outlines, taken from `volume` whatever each outline's `source` names
/// (the caller picks the volume). Throws InputError naming `what` and the outline's index when
/// its slice is outside the volume, its polygon is invalid, or it holds no voxel centre (off the
/// slice). Pure, single-threaded (outlines are small).
std::vector<Rgb8> collectSamples(const Volume<Rgb8>& volume, const std::vector<Outline>& outlines,
                                 const std::string& what = "outline");

}  // namespace cryoatlas::segment
