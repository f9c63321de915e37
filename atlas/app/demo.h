// The main job on built-in data (`cryoatlas demo OUT`): generates the phantom into OUT/phantom,
// builds the atlas OUT/atlas from its slice stacks exactly as a curator would (ingest the RGB and
// CT stacks from disk, register the CT to the RGB from landmarks, commit the example recipes as
// entries under a part-of hierarchy), replays every entry from the raw data, verifies the atlas,
// renders the gallery of examples/phantom/*.scene.json to OUT/gallery, and writes a few raw slice
// images to OUT/images. The recipes and scenes are embedded (demo_examples.h).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "atlas/app/execution.h"
#include "atlas/app/phantom.h"
#include "atlas/app/registration.h"
#include "atlas/app/replay.h"

namespace cryoatlas::app {

struct DemoRequest {
    std::string out;
    ingest::PhantomOptions phantom;
    bool force = false;  ///< replace OUT/phantom, OUT/atlas and OUT/images if present
};

struct DemoResult {
    std::string atlas, phantomDir;
    PhantomResult phantom;
    store::SourceRecord rgb, ct;
    LandmarkRegistration registration;
    int64_t committed = 0;
    ReplaySummary replay;
    int64_t blobsChecked = 0;
    nlohmann::json gallery;  ///< per scene: scene, image, shows, seconds
    std::vector<std::string> images;
    double seconds = 0;
};
nlohmann::json toJson(const DemoResult& r);

/// Runs the demo; its stages and each commit go to exec's log. A failed demo removes what it
/// wrote. UsageError (field "out") when OUT/phantom, OUT/atlas or OUT/images exist (without
/// force); VerificationError when a replay or the verify finds a difference.
DemoResult runDemo(const DemoRequest& r, const Execution& exec);

}  // namespace cryoatlas::app
