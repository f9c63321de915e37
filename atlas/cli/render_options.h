// What `cryoatlas render` takes on the command line, and the scene it describes.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "render/scene.h"

namespace cryoatlas::cli {

/// Unset optionals and empty strings leave the scene file's value (or the default scene's,
/// without a file) as it is.
struct RenderRunOptions {
    std::string atlas;
    std::string scene;  ///< SCENE.json, or empty for the default scene
    std::string out;    ///< IMG.png / IMG.exr, or with `path` the frames' directory
    std::string path;   ///< PATH.json (schema/path.schema.json): a fly-through, or empty
    std::string aovs;   ///< "depth,id,normal", any subset
    // Entry selection: given any of these, they replace the scene's entries (names first, then
    // one query made of the query options that are set).
    std::vector<std::string> entries;  ///< NAME or NAME@V (comma-separated lists allowed)
    std::string queryName;             ///< glob
    std::vector<std::string> queryTags;
    std::string queryOntology, queryUnder, queryOverlaps;
    // Overrides.
    std::vector<std::string> cuts;  ///< "z>120"; replace the scene's cuts
    bool noCuts = false;            ///< drop the scene's cuts
    std::string view, size, colour, projection, background;
    std::string eye, lookAt, up;
    std::optional<double> fov, zoom, opacity, nearMm, attenuationMm;
    std::optional<int> rays;
    std::optional<double> steps;
    bool blocky = false, noRefine = false;
};

/// The scene the options describe: the file (parsed and validated), or the default scene, with
/// every given flag applied on top. Throws InputError/UsageError naming the bad value.
render::Scene sceneFromOptions(const RenderRunOptions& o);

/// UsageError unless `out` names an image writeRender takes (.png .tif .tiff .jpg .jpeg .exr) in
/// an existing directory; checked before any work so that a typo costs nothing.
void checkRenderOutput(const std::string& out);

}  // namespace cryoatlas::cli
