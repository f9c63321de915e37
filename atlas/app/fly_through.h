// A fly-through (virtual endoscopy): one scene rendered from every pose of a camera path
// (render/camera_path.h) into DIR/frame_0000.png, frame_0001.png, ... The frames share one set of
// source views and entry views, so each selected grid is read and each source mapped once
// however many frames there are; every frame goes through renderAtlasScene (render.h), as a
// single `render` would, with the scene's camera moved onto the path.
//
// What is written is written whole: the directory is checked (made, if only it is missing) and
// probed before any work, each frame is written under a hidden name and renamed into place, and
// when a frame fails (or the run is cancelled) the frames this run already wrote are removed.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/app/execution.h"
#include "render/camera_path.h"
#include "render/scene.h"
#include "store/atlas.h"

namespace cryoatlas::app {

struct PathRender {
    std::vector<std::filesystem::path> files;  ///< the frames, in order
    std::vector<render::PathPose> poses;       ///< one per frame
    double lengthMm = 0.0;                     ///< the path's arc length
    int width = 0, height = 0, entries = 0;
    int64_t rays = 0, hits = 0;
    int64_t gridBytesRead = 0, atlasGridBytes = 0;  ///< over all frames (grids are read once)
    double renderSeconds = 0.0, writeSeconds = 0.0;
};

/// The file name of frame `index` of `frames`: frame_0000.png, zero-padded to at least 4 digits
/// (more when there are more than 10000 frames, so names sort in order).
std::string frameFileName(int index, int frames);

/// Renders `scene` from each pose of `path` (up from the scene camera's up) into `outDir`,
/// PNG frames of the scene's image size. Throws UsageError when `outDir` is not a directory
/// that can be written (or made: its parent must exist), InputError for a bad path or scene
/// value, and what renderAtlasScene throws; nothing is left behind then. Threads: exec's arena.
PathRender renderAtlasPath(const store::Atlas& atlas, const render::Scene& scene,
                           const render::CameraPath& path, const std::filesystem::path& outDir,
                           const Execution& exec);

/// The --json report of a fly-through.
nlohmann::json toJson(const PathRender& r);

}  // namespace cryoatlas::app
