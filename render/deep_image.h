// A frame traced by several processes, each taking one part of z (ray_hits.h ZPart), and
// composited into the image that one process tracing whole rays gives, byte for byte.
//
// Plain sort-last compositing (each process's RGBA image, blended in slab order) cannot give
// that image: an entry that spans several parts would be hit once per part, and only its first
// hit along the ray may count, refined in a bracket that may straddle the part boundary. So each
// process keeps, per ray, every hit it found with the index of the sample that found it: a deep
// image. The merge keeps, per ray and entry, the hit of the lowest sample (the first along the
// whole ray), orders them by (t, id), cuts them at the first opaque hit and composites each
// pixel's rays as the ray caster does (ray_hits.h PixelComposite). docs/scale.md gives its size.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "atlas/core/progress.h"
#include "render/ray_caster.h"
#include "render/ray_hits.h"

namespace cryoatlas::render {

/// One hit in a deep image: the entry by its index in the entries.
struct DeepHit {
    double t = 0.0;
    int64_t sample = 0;
    uint32_t entry = 0;
    uint32_t cutFace = 0;
    double normal[3] = {0.0, 0.0, 0.0};
    double colour[3] = {0.0, 0.0, 0.0};
};

/// Every ray's hits in one part of z, rays in frame order (pixel, then the ray within it).
struct DeepImage {
    int width = 0, height = 0, raysPerPixel = 1;
    std::vector<uint32_t> counts;  ///< hits per ray
    std::vector<DeepHit> hits;     ///< the rays' hits, one ray after another
    RenderStats stats;             ///< of this part's trace
};

/// The parts of z for n processes: the selected entries' world z range cut into n equal slabs,
/// the outer parts open to +-infinity. Any cut gives the same image; equal slabs share the work.
std::vector<ZPart> zParts(const std::vector<RenderEntry>& entries, int n);

/// Traces the frame's rays within `part` (traceFrameHits) into a deep image.
DeepImage traceDeepImage(const Scene& scene, const std::vector<RenderEntry>& entries,
                         const ZPart& part, bool threaded = true, const Progress* progress = nullptr);

/// Merges the deep images of the parts of one frame (any order; together they must cover z) and
/// composites the image. UsageError when they are not of the same frame. stats: the parts'
/// counters added up, rays counted once; traceSeconds: the slowest part's trace plus the merge.
RenderResult compositeDeepImages(const Scene& scene, const std::vector<RenderEntry>& entries,
                                 const std::vector<DeepImage>& parts, bool threaded = true);

/// The deep image as bytes for another process, and back (UsageError on bytes that are not one).
std::string packDeepImage(const DeepImage& image);
DeepImage unpackDeepImage(const std::string& bytes);

}  // namespace cryoatlas::render
