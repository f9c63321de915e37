// One frame rendered by the processes that share a run (atlas/core/ranks.h): each traces its
// part of z (deep_image.h zParts) into a deep image, the other processes send theirs to rank 0,
// and rank 0 composites the frame: the image one process gives, byte for byte. Every process
// holds the same entries (their masks are small; each maps its sources and pages in only what
// its part's rays touch).
#pragma once

#include <optional>
#include <vector>

#include "atlas/core/progress.h"
#include "atlas/core/ranks.h"
#include "render/ray_caster.h"

namespace cryoatlas::render {

/// Collective. Returns the frame on rank 0 and nullopt on the others. A failure on any process
/// (a scene value that cannot be rendered, a cancelled frame, rank 0's compositing) is thrown on
/// every process.
std::optional<RenderResult> renderAcross(const Scene& scene, const std::vector<RenderEntry>& entries,
                                         Ranks& ranks, bool threaded = true,
                                         const Progress* progress = nullptr);

}  // namespace cryoatlas::render
