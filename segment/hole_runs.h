// The steps of 3-D hole filling (fill_holes.cpp) that the slab-streaming fill
// (slab_components.h) shares with it, so both decide which background components are holes the
// same way: the background as a mask, and the marking of background components that touch the
// volume's border or leave the region. Internal to segment.
#pragma once

#include <cstdint>
#include <vector>

#include "atlas/core/mask.h"
#include "segment/components.h"

namespace cryoatlas::segment {

/// The background inside the volume: ~mask with the padding bits kept zero. Threaded over rows.
/// `mask` must not be empty (rows of zero width have no last word).
Mask complementOf(const Mask& mask, bool threaded);

/// InputError when `region` is non-null and its dims differ from the mask's; `what` names the
/// operation.
void checkRegion(const Mask& mask, const Mask* region, const char* what);

/// Sets open[id] (sized t.count + 1, zero or already marked) for every component of the
/// background labelling `t` that has a run on a border row (y = 0, y = dims.y - 1, and the
/// first or the last z plane of `t` when firstZBorder or lastZBorder), a run reaching x = 0 or
/// x = dims.x, or a run meeting a voxel outside `region` (same dims as t, or null). Threaded;
/// the flags are the same for any thread count.
void markOpenComponents(const ComponentRuns& t, const Mask* region, bool firstZBorder,
                        bool lastZBorder, std::vector<uint8_t>& open, bool threaded);

}  // namespace cryoatlas::segment
