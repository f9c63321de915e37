// Surface ray casting through the selected entries (DESIGN.md section 3, "Rendering").
//
// Per ray: clip to the kept side of every cut plane (an interval, since the kept region is an
// intersection of half-spaces), then per entry that the ray's tile of the frame can show
// (entry_tiles.h), in that entry's own voxel index space (an affine map of the world ray, so t
// stays in world mm): step through the occupied octants of the occupied dual bricks of its mask
// (entry_grid.h) with a fixed number of samples per voxel along the ray's own direction, so
// anisotropic voxels cost no more than cubes. The first sample whose interpolated mask reaches
// 0.5, and whose filtered mask does too unless the structure is about a voxel thin (ray_caster.cpp,
// onEntry: the bulges of the interpolated level at the voxel staircase would fringe every
// silhouette), closes the bracket [last outside, first inside]; the surface is then located
// inside it:
//  - colour entries: the colours RGB1, RGB2 at the ends of the (sub-)bracket where the
//    interpolated colour enters the ellipsoid set; the surface is where the straight RGB line
//    crosses the nearest ellipsoid (the quadratic in the cancellation-free form);
//  - threshold entries: where the interpolated scalar crosses the interval's bound (linear);
//  - for mask surfaces, and where the colour or scalar does not explain the boundary
//    (morphology, components or edits cut it), the 0.5 crossing of the filtered mask
//    (entry_grid.h) within a voxel of the interpolated mask's, by bisection.
// The colour crossing is searched within one voxel either side of the mask's 0.5 crossing, since
// a classification boundary lies between the centres of an inside and an outside voxel.
// Blocky mode instead walks voxels exactly (Amanatides-Woo) and stops at the first set voxel's
// face: the baseline without sub-voxel location.
// A ray that starts (at the camera or at a cut) inside an entry shows that entry's raw colours,
// unshaded: a cut face. Each entry's hit depends on that entry and the ray alone (ray_hits.h);
// entries are traversed nearest first, each only as far as its hit could still lie in front of
// the nearest opaque hit so far; semi-transparent hits composite front to back. A frame can also
// be traced in parts of z by several processes and composited to the same bytes (deep_image.h). Normals are the normalised sum of
// the R, G and B gradients (each oriented like the mask's gradient, so that they add up instead
// of cancelling), or the scalar or mask gradient, in world mm, facing the viewer; shading is
// Phong in linear light on the sRGB-decoded colour, the texture taken one voxel inside the
// surface (at the surface, partial volume washes the tissue colour out).
//
// Threaded over bands of rows; every pixel is a pure function of the scene, so the image does not
// depend on the thread count.
#pragma once

#include <cstdint>
#include <vector>

#include "atlas/core/progress.h"
#include "render/camera.h"
#include "render/render_entry.h"
#include "render/scene.h"

namespace cryoatlas::render {

/// A rendered frame: linear RGB (not sRGB-encoded), and the AOVs of the front-most hit per
/// pixel (averaged over the rays of the pixel that hit the same entry). Rows top to bottom.
struct RenderImage {
    int width = 0, height = 0;
    std::vector<float> rgb;      ///< 3 per pixel, linear, in [0, 1]
    std::vector<float> depth;    ///< mm along the ray from the eye; 0 where nothing was hit
    std::vector<uint32_t> id;    ///< RenderEntry::id of the front-most hit, 0 = background
    std::vector<float> normal;   ///< 3 per pixel, world unit normal facing the viewer; 0 = none
    std::vector<uint8_t> cutFace;  ///< 1 where the front-most hit is a cut face
};

struct RenderStats {
    int64_t rays = 0;
    int64_t samples = 0;          ///< mask samples along rays
    int64_t bricksVisited = 0;    ///< occupied (dual) bricks entered by rays
    int64_t voxelsVisited = 0;    ///< blocky mode: voxels stepped through
    int64_t hits = 0;             ///< surface hits (before compositing)
    int64_t cutFaceHits = 0;
    int64_t refinedByColour = 0, refinedByThreshold = 0, refinedByMask = 0;
    int64_t gatheredBytes = 0;    ///< deep images the other processes sent (render_across.h)
    double prepareSeconds = 0.0;  ///< ordering and clipping the entries for this frame
    double traceSeconds = 0.0;
    /// Adds another trace's counters (samples .. refinedByMask; not rays, bytes or seconds).
    void addCounters(const RenderStats& o) {
        samples += o.samples; bricksVisited += o.bricksVisited; voxelsVisited += o.voxelsVisited;
        hits += o.hits; cutFaceHits += o.cutFaceHits; refinedByColour += o.refinedByColour;
        refinedByThreshold += o.refinedByThreshold; refinedByMask += o.refinedByMask;
    }
};

struct RenderResult {
    RenderImage image;
    RenderStats stats;
    Camera camera;
};

/// The world box of the entries' set voxels (what named views frame).
Box entriesBounds(const std::vector<RenderEntry>& entries);

/// Progressive frames (the workbench's 3-D view while the camera moves, then rests): the coarse
/// pass traces only the pixels whose x and y are both multiples of kCoarseStride (1 in 16), and
/// the rest pass traces the other pixels, taking those from the coarse pass of the same frame.
/// A rest pass after a coarse pass gives the bytes of the whole frame rendered at once.
enum class RenderPass { Whole, Coarse, Rest };
constexpr int kCoarseStride = 4;

struct Dims2 {
    int width = 0, height = 0;
};
/// The image a pass returns for a frame of width x height: the frame itself, or for the coarse
/// pass ceil(width / 4) x ceil(height / 4), whose pixel (i, j) is the frame's pixel (4i, 4j).
Dims2 passSize(RenderPass pass, int width, int height);

/// Renders `entries` as the scene says (its camera, cuts, light, quality and image size; its
/// selectors are not consulted: `entries` is what they resolved to). Entries must have resolved
/// sources (resolveSources). Throws InputError on an invalid scene value. Threaded over rows
/// when `threaded`; the image does not depend on the thread count. With `progress`, every 16th
/// pixel first checks whether the frame was cancelled (CancelledError: a superseded frame stops
/// within milliseconds). `pass` renders one pass of a progressive frame; the rest pass needs
/// `coarse`, the coarse pass's image of the same scene and entries (UsageError without it).
/// stats.rays counts the rays this call traced.
RenderResult renderScene(const Scene& scene, const std::vector<RenderEntry>& entries,
                         bool threaded = true, const Progress* progress = nullptr,
                         RenderPass pass = RenderPass::Whole, const RenderImage* coarse = nullptr);

/// One ray's front-most hit, for tests: nullopt-like `hit == false` when nothing is hit.
struct RayHit {
    bool hit = false;
    double t = 0.0;           ///< mm
    int id = 0;
    glm::dvec3 normal{0.0};   ///< world, unit, facing the ray's origin
    glm::dvec3 colour{0.0};   ///< linear RGB after shading (cut faces: the raw colour)
    bool cutFace = false;
};
/// Traces a single ray through the scene's cuts and quality settings (no compositing beyond the
/// first opaque hit). Pure, thread-safe.
RayHit traceRay(const Scene& scene, const std::vector<RenderEntry>& entries, const Ray& ray);

}  // namespace cryoatlas::render
