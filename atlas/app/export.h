// Writing atlas entries in the formats curators use elsewhere (`export`, the API's download):
// label formats put every selected entry into one file on their common source grid, in the atlas
// world (LPS; interop/world_frame.h): seg.nrrd as 3D Slicer's segmentation (overlapping entries
// in extra layers), nii and nrrd as one label volume (overlaps refused). Mesh formats write one
// closed surface per entry in world mm: one file for one entry, else a directory of NAME.stl /
// .obj / .gltf. Colours: the atlas records none, so entries take the interop palette in the
// order selected. Two versions of one entry are both written, named NAME@V. Only reads the atlas.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atlas/app/execution.h"
#include "atlas/app/selection.h"
#include "store/atlas.h"

namespace cryoatlas::app {

struct ExportRequest {
    Selection selection;
    std::string format;  ///< seg.nrrd, nii, nrrd, stl, obj, gltf
    std::string out;     ///< a file, or a directory (for several meshes, or ending in '/')
    int smoothing = 1;   ///< meshes: Gaussian passes over the occupancy, 0..8
};

struct ExportedFile {
    std::string path, entry;  ///< entry: meshes only
    int64_t bytes = 0;
    double seconds = 0;
    nlohmann::json details;   ///< layers and segments, or triangles, volumes and closure
};

struct ExportResult {
    std::string format;
    size_t entries = 0;
    std::vector<ExportedFile> files;
    double loadSeconds = 0, seconds = 0;
};
nlohmann::json toJson(const ExportResult& r);

/// Validates the request before reading anything (UsageError naming format, out, smoothing),
/// then writes. InputError when nothing with a mask is selected.
ExportResult exportEntries(const store::Atlas& atlas, const ExportRequest& r, const Execution& exec);

/// True for a label format (one file), false for a mesh format; UsageError (field "format")
/// naming the valid ones otherwise.
bool isLabelFormat(const std::string& format);

}  // namespace cryoatlas::app
