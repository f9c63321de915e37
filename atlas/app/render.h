// Rendering atlas entries, for `render`, the API's render endpoint, the workbench's 3-D view and
// the demo's gallery: a scene (render/scene.h) is resolved against the atlas into render entries,
// rendered into an image buffer with its statistics, and written or encoded by the caller.
//
// Only what the scene needs is read: each selected entry's mask blob (never the other entries'),
// its recipe row (for the ellipsoid set or threshold interval), and its sources, memory-mapped
// (source_views.h) so that only the pages rays touch are paged in; a source that several entries
// use is mapped once. The atlas is only read: nothing in it is written or locked.
// The stages, each timed: open (selectors resolved to mask versions: a name gives the newest
// version or the one named, a query the newest version of each match, as `ls` does; groups and
// tombstones have no mask and are skipped by queries, refused by name; duplicates dropped, ids
// 1..n in scene order), grids (the selected blobs flattened into EntryGrids on their sources'
// grids), prepare (recipes to quadrics or threshold intervals, fields and styles), trace.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/app/coarse_frames.h"
#include "atlas/app/execution.h"
#include "atlas/app/entry_views.h"
#include "atlas/app/source_views.h"
#include "atlas/core/ranks.h"
#include "render/image_output.h"
#include "render/ray_caster.h"
#include "render/scene.h"
#include "store/atlas.h"

namespace cryoatlas::app {

/// One entry as it was rendered.
struct RenderedEntry {
    std::string name;
    int64_t version = 0;
    int id = 0;
    std::string source;
    std::string surface, normal;  ///< the surface and normal sources used
    render::EntryStyle style;
    std::string textureSource;    ///< empty: an artificial colour
    bool textured = false;
    size_t ellipsoids = 0;
    int64_t gridBlobBytes = 0;
    int64_t gridLeaves = 0;
};

/// One source as the frame touched it.
struct RenderedSource {
    std::string name;
    VoxelType type = VoxelType::UInt8;
    Dims dims{};
    int64_t bytes = 0, bytesTouched = 0, bricksTouched = 0;
    bool mapped = false;
};

/// Which pass of a progressive frame to render (render/ray_caster.h), for `client`, whose coarse
/// passes `frames` keeps: a coarse pass is kept there, and a rest pass completes the coarse pass
/// kept for the same frame; without one (none kept, another frame's, no `frames`) it renders the
/// whole frame.
struct FramePass {
    render::RenderPass pass = render::RenderPass::Whole;
    CoarseFrames* frames = nullptr;
    std::string client;
};

struct SceneRender {
    std::optional<render::RenderResult> frame;  ///< image (linear float, AOVs), statistics, camera
    render::RenderPass pass = render::RenderPass::Whole;  ///< the pass rendered
    render::Scene scene;
    std::vector<RenderedEntry> entries;
    std::vector<RenderedSource> sources;
    int64_t gridBytesRead = 0, atlasGridBytes = 0;
    int processes = 1;  ///< that traced the frame (render_across.h); their sources' bytes add up
    double openSeconds = 0, loadGridsSeconds = 0, prepareSeconds = 0;
};

/// The --json report of a render (files: what was written, beauty image first; write: seconds).
nlohmann::json toJson(const SceneRender& r, const std::vector<std::string>& files = {},
                      double writeSeconds = 0.0);

/// Resolves `scene` against `atlas` and renders it in exec's arena. `views` (optional) keeps
/// sources mapped across calls (a server's); without, the call maps its own; `entries`
/// (optional) keeps the versions' grids and boundaries the same way (gridBytesRead then counts
/// only what this call read); `pass` renders one pass of a progressive frame. exec's progress
/// can cancel the frame between rows (CancelledError). With `ranks` of several processes, the
/// call is collective: each traces a part of z (render/render_across.h), and only rank 0's
/// result has the frame (the others' `frame` is empty); any process's failure is thrown on all.
/// Throws NotFoundError (unknown entry,
/// version or source), InputError (a group or deleted entry, nothing to render, a recipe or
/// scene value that cannot be rendered), VerificationError (a missing or damaged blob).
SceneRender renderAtlasScene(const store::Atlas& atlas, const render::Scene& scene,
                             const Execution& exec, SourceViews* views = nullptr,
                             EntryViews* entries = nullptr, const FramePass& pass = {},
                             Ranks* ranks = nullptr);

}  // namespace cryoatlas::app
