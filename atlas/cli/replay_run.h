// Replaying entry versions from the raw data, shared by `replay` and `demo`: recipes run through
// an AtlasResolver whose entries are the replay's own recomputed masks and whose sources are
// hashed again on loading.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "store/replay.h"

namespace cryoatlas::cli {

struct ReplaySummary {
    std::vector<store::ReplayOutcome> outcomes;
    int64_t matched = 0, total = 0;
    nlohmann::json doc;  ///< per version: hashes, match, voxel difference, time
    std::string text;    ///< "replayed N version(s): ..."
};

/// Replays `targets` (everything when empty); `onLine` gets one progress line per version.
ReplaySummary replayAtlas(const store::Atlas& atlas, const std::vector<store::VersionRef>& targets,
                          const std::function<void(const std::string&)>& onLine = {});

}  // namespace cryoatlas::cli
