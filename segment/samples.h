// Colour samples for the ellipsoid fit: the RGB triples of the voxels inside outlines drawn on
// slices of a colour source. Inclusion follows the project's one polygon rule (polygonSpans), and
// the order is fixed (outline by outline, rows up, x across), so recollecting the samples from
// the same outlines gives the same list, and the fit the same ellipsoid.
#pragma once

#include <vector>

#include "atlas/core/volume.h"
#include "segment/recipe.h"

namespace cryoatlas::segment {

/// The triples inside the outlines. Throws InputError when an outline's z is outside the volume
/// (naming it) or its polygon is invalid. Pure, single-threaded (outlines are small).
std::vector<Rgb8> collectSamples(const Volume<Rgb8>& volume, const std::vector<Outline>& outlines);

}  // namespace cryoatlas::segment
