// What a ray meets, and how the rays of a pixel become its colour and AOVs: shared by the ray
// caster (ray_caster.cpp, one process tracing whole rays) and by frames traced in parts of z by
// several processes (deep_image.h), so that both composite the same hits into the same bytes.
//
// Each entry's hit along a ray is a function of that entry and the ray alone: the first sample
// (of the fixed sample positions from the entry's box entry) whose interpolated mask reaches 0.5,
// refined inside its bracket, never further than 2 voxels outside the bracket. The visible hits
// are all entries' hits ordered by (t, id) up to and including the first opaque one. The ray
// caster skips work behind opaque hits only where that cannot change this result.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include <glm/glm.hpp>
#include <tbb/parallel_for.h>

#include "atlas/core/progress.h"
#include "render/ray_caster.h"
#include "render/render_entry.h"

namespace cryoatlas::render {

struct Hit {
    double t = std::numeric_limits<double>::infinity();
    const RenderEntry* entry = nullptr;
    bool cutFace = false;
    glm::dvec3 normal{0.0};  ///< world, unit, facing the viewer
    glm::dvec3 colour{0.0};  ///< linear, shaded (cut faces: raw)
    /// The index of the sample that found the hit, along the entry's march (0 = the first
    /// sample; a part of z that sees the entry first along the ray has the lowest).
    int64_t sample = 0;
};

/// Orders hits by (t, entry id) and drops what the first opaque hit hides.
void keepVisible(std::vector<Hit>& hits);

/// The rays of one pixel, composited (front to back by opacity over the background) and
/// averaged; the AOVs are those of the entry most of the pixel's rays hit first (ties: the
/// lower id), averaged over those rays.
class PixelComposite {
public:
    void clear();
    /// One ray's visible hits (keepVisible's order); background in linear RGB.
    void addRay(const std::vector<Hit>& visible, const glm::dvec3& background);
    /// Writes the pixel p of `image` (its RGB clamped to [0, 1]).
    void write(RenderImage& image, size_t p) const;

private:
    glm::dvec3 mSum{0.0};
    int mRays = 0;
    std::vector<Hit> mFronts;
};

/// Runs rows(y0, y1) over [0, height), in bands of 4 rows on threads when `threaded`.
template <typename Rows>
void forRows(int height, bool threaded, Rows&& rows) {
    if (threaded)
        tbb::parallel_for(tbb::blocked_range<int>(0, height, 4),
                          [&](const tbb::blocked_range<int>& r) { rows(r.begin(), r.end()); });
    else
        rows(0, height);
}

/// A zeroed frame of width x height (background black, no hits).
RenderImage blankImage(int width, int height);

/// A part of a frame that one of several processes traces: the samples of each ray between its
/// crossings of z = zLo and z = zHi (zLo <= zHi; equal: an empty part). The sample positions
/// stay those of the whole ray, and the parts of a ray split its samples by index at the t where
/// the ray crosses each plane (a sample on a plane goes to the part after it along the ray), so
/// that the two parts beside z = c (the same double on both sides) take every sample exactly
/// once. A ray with no z component belongs to the part with zLo <= z < zHi. Default: all of z.
struct ZPart {
    double zLo = -std::numeric_limits<double>::infinity();
    double zHi = std::numeric_limits<double>::infinity();
    bool whole() const { return zLo == -std::numeric_limits<double>::infinity() &&
                                zHi == std::numeric_limits<double>::infinity(); }
};

/// Receives the hits of ray `ray` (pixel index * rays per pixel + the ray within the pixel).
/// Called once per ray, with the part's hits: for a whole part the visible hits; for a part of z
/// every hit found there that could be visible (deep_image.h merges them). The rays of one image
/// row come from one thread, in order; rows come from several threads.
using RayHitsSink = std::function<void(size_t ray, const std::vector<Hit>& hits)>;

/// Traces every ray of the frame (scene.image size, quality.raysPerPixel) within `part`, giving
/// each ray's hits to `sink`. Throws InputError on an invalid scene value, and for quality.blocky
/// with a part of z (voxel-face rendering is traced whole). `progress` cancels between pixels.
RenderStats traceFrameHits(const Scene& scene, const std::vector<RenderEntry>& entries,
                           const ZPart& part, bool threaded, const Progress* progress,
                           const RayHitsSink& sink);

}  // namespace cryoatlas::render
