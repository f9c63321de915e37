// Slices of a source for looking at data (`slice`, the API's slice endpoint, the workbench's three
// views): the slice normal to x, y or z, at a zoom (output pixels per voxel along the slice's
// axes; below 1 a box average of whole voxels, above 1 nearest neighbour), colour as stored and
// scalars windowed to 8 bits (CT and MRI: a grey window lo..hi in the source's units, the slice's
// own range by default), as an 8-bit image in the (u, v) layout of slice_plane.h. Reads only the
// slice's voxels from the memory-mapped blob, so a slice of a large source costs a slice.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "atlas/app/source_views.h"
#include "segment/slice_plane.h"

namespace cryoatlas::app {

struct SliceRequest {
    std::string source;
    segment::SlicePlane plane;
    double zoom = 1.0;                  ///< (0, 16]
    std::optional<glm::dvec2> window;   ///< grey window lo, hi (scalars only)
};

/// An 8-bit image, interleaved, rows top (v = 0) to bottom.
struct Image8 {
    int width = 0, height = 0, channels = 3;
    std::vector<uint8_t> pixels;
};

/// The slice image. NotFoundError for an unknown source, UsageError (fields "slice", "zoom",
/// "window") for a slice outside the source, a zoom outside (0, 16], lo >= hi.
Image8 sliceImage(SourceViews& views, const SliceRequest& r);

/// The voxel's raw value (a triple, or a scalar) at (x, y, z) of a source; UsageError outside.
nlohmann::json voxelValue(SourceViews& views, const std::string& source, const std::array<int64_t, 3>& voxel);

}  // namespace cryoatlas::app
